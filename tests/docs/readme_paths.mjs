// Every file a guide names exists (issue 22): README.md and the room guides name files in
// backticks (`core/src/gram.cpp`, `quell/plant.hpp`) and in Markdown links. A name counts as a
// file when it ends in a source or data extension or starts with a top-level folder; it is
// looked up from the repository root, from the guide's own folder, and (headers) from
// core/include; a bare file name (`demo.sh`) must be the name of some file of the repository.
// Built outputs (`build/...`), installed paths and templates (`<id>`, `{id}`,
// `*`) are not files of the repository and are skipped.
//
//   node tests/docs/readme_paths.mjs REPO_ROOT
import fs from 'node:fs';
import path from 'node:path';

const root = path.resolve(process.argv[2] ?? '.');
const guides = ['README.md', 'core/README.md', 'server/README.md', 'proto/README.md',
  'tests/bench/README.md'];
const topLevel = new Set(fs.readdirSync(root).filter((e) => !e.startsWith('.') || e === '.ci'));
const fileLike = /\.(cpp|hpp|h|py|sh|mjs|js|json|yaml|yml|xml|idl|md|txt|csv|cmake|html|css|png|svg)$/;
const skipped = /[<>{}*$~ ]|^build\/|^\.\.\/|^\/|^https?:|^-|^(bin|lib|share|include)\//;

function candidates(text) {
  const names = [];
  for (const m of text.matchAll(/`([^`\n]+)`/g)) names.push(m[1]);
  for (const m of text.matchAll(/\]\(([^)\s]+)\)/g)) names.push(m[1]);
  return names
    .map((n) => n.replace(/#.*$/, '').replace(/:\d+$/, '').trim())
    .filter((n) => n && !skipped.test(n) && !n.includes('=') && !/^\.\w+$/.test(n))
    .filter((n) => fileLike.test(n) || topLevel.has(n.split('/')[0]) && n.includes('/'));
}

// Base names of the repository's files, for bare names.
const baseNames = new Set();
(function walk(dir) {
  for (const e of fs.readdirSync(dir, { withFileTypes: true })) {
    if (e.name === 'node_modules' || e.name === 'build' || e.name === '.git') continue;
    if (e.isDirectory()) walk(path.join(dir, e.name));
    else baseNames.add(e.name);
  }
})(root);

let missing = 0;
let checked = 0;
for (const guide of guides) {
  const text = fs.readFileSync(path.join(root, guide), 'utf8');
  const dir = path.dirname(path.join(root, guide));
  for (const name of new Set(candidates(text))) {
    const places = [path.join(root, name), path.join(dir, name),
      path.join(root, 'core/include', name)];
    ++checked;
    const bare = !name.includes('/') && baseNames.has(name);
    if (!bare && !places.some((p) => fs.existsSync(p))) {
      console.error(`${guide}: names '${name}', which does not exist`);
      ++missing;
    }
  }
}
console.log(`readme paths: ${checked} names in ${guides.length} guides, ${missing} missing`);
process.exit(missing === 0 && checked > 0 ? 0 : 1);
