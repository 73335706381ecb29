// Checks docker/compose.yaml without a docker engine (none on these machines): it parses, runs
// quell serve and the example DDS controller from the image that docker/Dockerfile builds, the
// controller waits for quell's healthcheck, that healthcheck asks GET /api/v1/health through a
// script the image installs, and the REST port is published on the host's loopback only.
//
//   node check_compose.mjs COMPOSE_YAML DOCKER_NODE_MODULES
import { existsSync, readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';

const [composePath, nodeModules] = process.argv.slice(2);
if (!composePath || !nodeModules) {
  console.error('usage: node check_compose.mjs COMPOSE_YAML DOCKER_NODE_MODULES');
  process.exit(2);
}
// js-yaml comes with dockerfilelint (docker/package-lock.json).
const yaml = createRequire(path.resolve(nodeModules, '..', 'package.json'))('js-yaml');
const compose = yaml.safeLoad(readFileSync(composePath, 'utf8'));
const dir = path.dirname(composePath);
const problems = [];
const check = (ok, message) => { if (!ok) problems.push(message); };

const services = compose.services ?? {};
for (const name of ['quell', 'controller']) {
  const service = services[name];
  check(service, `no service '${name}'`);
  if (!service) continue;
  const build = service.build ?? {};
  const dockerfile = path.resolve(dir, build.context ?? '.', build.dockerfile ?? 'Dockerfile');
  check(existsSync(dockerfile), `${name}: build.dockerfile ${dockerfile} does not exist`);
}
const quell = services.quell ?? {};
const controller = services.controller ?? {};
const words = (command) => (Array.isArray(command) ? command : String(command ?? '').split(/\s+/));

const serve = words(quell.command);
check(serve[0] === 'quell' && serve[1] === 'serve', `quell: command must be 'quell serve ...', got ${serve.join(' ')}`);
check(serve.includes('--dds-domain'), 'quell: no --dds-domain');
check(serve.includes('--web-root'), 'quell: no --web-root');
const domain = (w) => w[w.indexOf('--dds-domain') + 1];
const control = words(controller.command);
check(control[0] === 'quell-controller', `controller: command must run quell-controller, got ${control.join(' ')}`);
check(control.includes('--dds-domain') && domain(control) === domain(serve),
      'controller: --dds-domain must be the same as quell serve\'s');

const valueOf = (w, option) => (w.includes(option) ? w[w.indexOf(option) + 1] : undefined);
for (const [name, w] of [['quell', serve], ['controller', control]]) {
  // The default profile (quell_loopback) never leaves the container.
  check(valueOf(w, '--dds-profile') === 'quell_network', `${name}: --dds-profile must be quell_network`);
  check(/share\/quell\/quell_qos\.xml$/.test(valueOf(w, '--dds-qos') ?? ''),
        `${name}: --dds-qos must be the installed share/quell/quell_qos.xml`);
}

const test = words(quell.healthcheck?.test);
check(test[0] === 'CMD' && /healthcheck\.sh$/.test(test[1] ?? ''), `quell: healthcheck must run healthcheck.sh, got ${test.join(' ')}`);
const script = readFileSync(path.join(dir, 'healthcheck.sh'), 'utf8');
// The image must hold the script where the healthcheck runs it.
const dockerfile = readFileSync(path.join(dir, 'Dockerfile'), 'utf8');
check(new RegExp(`^COPY\\s+docker/healthcheck\\.sh\\s+${test[1]}\\s*$`, 'm').test(dockerfile),
      `quell: the Dockerfile does not COPY docker/healthcheck.sh to ${test[1]}`);
check(script.includes('/api/v1/health'), 'docker/healthcheck.sh does not ask /api/v1/health');
const listen = serve[serve.indexOf('--listen') + 1] ?? '';
check(listen.endsWith(`:${test[3]}`), `quell: healthcheck port ${test[3]} is not the --listen port (${listen})`);
check(controller.depends_on?.quell?.condition === 'service_healthy',
      'controller: must depend on quell with condition service_healthy');

for (const port of quell.ports ?? []) {
  check(String(port).startsWith('127.0.0.1:'), `quell: port ${port} is not published on 127.0.0.1 only`);
}
check((quell.volumes ?? []).some((v) => String(v).endsWith(':/var/lib/quell')), 'quell: no data volume on /var/lib/quell');

if (problems.length > 0) {
  for (const problem of problems) console.error(`${composePath}: ${problem}`);
  process.exit(1);
}
console.log(`${composePath}: services ${Object.keys(services).join(', ')} check out`);
