// Checks that docker/Dockerfile keeps one package list: its build stage installs
// scripts/packages.txt through scripts/setup.sh, and every other `apt-get install` takes its
// packages from a file written by docker/runtime-packages.sh, never from names typed into the
// Dockerfile (a second list that would drift from the first).
//
//   node check_dockerfile.mjs DOCKERFILE
import { readFileSync } from 'node:fs';

const [dockerfilePath] = process.argv.slice(2);
if (!dockerfilePath) {
  console.error('usage: node check_dockerfile.mjs DOCKERFILE');
  process.exit(2);
}

// Instructions with continuation lines joined and comment lines dropped.
function instructions(text) {
  const result = [];
  let current = '';
  for (const raw of text.split('\n')) {
    const line = raw.trim();
    if (!current && (line === '' || line.startsWith('#'))) continue;
    if (current && line.startsWith('#')) continue;
    if (line.endsWith('\\')) {
      current += line.slice(0, -1) + ' ';
      continue;
    }
    current += line;
    const match = /^(\w+)\s+(.*)$/s.exec(current);
    if (match) result.push({ keyword: match[1].toUpperCase(), args: match[2] });
    current = '';
  }
  return result;
}

const problems = [];
const all = instructions(readFileSync(dockerfilePath, 'utf8'));
const firstFrom = all.findIndex((i) => i.keyword === 'FROM');
const secondFrom = all.findIndex((i, index) => index > firstFrom && i.keyword === 'FROM');
const buildStage = all.slice(firstFrom, secondFrom < 0 ? all.length : secondFrom);
const runs = all.filter((i) => i.keyword === 'RUN');

const copies = buildStage.filter((i) => i.keyword === 'COPY').map((i) => i.args.split(/\s+/));
for (const needed of ['scripts/packages.txt', 'scripts/setup.sh']) {
  if (!copies.some((words) => words.slice(0, -1).includes(needed))) {
    problems.push(`the build stage does not COPY ${needed}`);
  }
}
if (!buildStage.some((i) => i.keyword === 'RUN' && /(^|[\s/])scripts\/setup\.sh\s+--no-build\b/.test(i.args))) {
  problems.push('the build stage does not RUN scripts/setup.sh --no-build (the one package list)');
}

// Files that docker/runtime-packages.sh writes: the only allowed source of other packages.
const derived = new Set();
for (const run of runs) {
  for (const m of run.args.matchAll(/runtime-packages\.sh\b[^&|;]*>\s*(\S+)/g)) derived.add(m[1]);
}

for (const run of runs) {
  for (const command of run.args.split(/&&|\|\||;/)) {
    const words = command.trim().split(/\s+/);
    const at = words.findIndex((w, k) => w === 'install' && k > 0 && /^(apt-get|apt|aptitude)$/.test(words[k - 1]));
    if (at < 0) continue;
    const packages = words.slice(at + 1).filter((w) => w !== '' && !w.startsWith('-'));
    const fromFile = packages.length === 2 && packages[0] === '$(cat' &&
                     derived.has(packages[1].replace(/\)$/, ''));
    if (!fromFile) {
      problems.push(`"${command.trim()}" names packages itself; install scripts/packages.txt ` +
                    'through scripts/setup.sh, or $(cat FILE) of a file written by docker/runtime-packages.sh');
    }
  }
}

if (problems.length > 0) {
  for (const problem of problems) console.error(`${dockerfilePath}: ${problem}`);
  process.exit(1);
}
console.log(`${dockerfilePath}: one package list (scripts/packages.txt via setup.sh; runtime from ${[...derived].join(', ')})`);
