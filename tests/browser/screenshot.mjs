// Takes the README's screenshot of the app: `polychrome serve` on the demo mesh with its
// scribbles (or MESH with --scribbles FILE), headless chromium, one PNG.
//   node tests/browser/screenshot.mjs build/polychrome docs/app.png [MESH [SCRIBBLES]]
import { spawn } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { createInterface } from 'node:readline';
import { fileURLToPath } from 'node:url';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const { chromium } = createRequire(join(root, 'web', 'package.json'))('playwright-core');
const [binary, out, mesh, scribbles] = process.argv.slice(2);
if (!binary || !out) {
  console.error('usage: node tests/browser/screenshot.mjs POLYCHROME OUT.png [MESH [SCRIBBLES]]');
  process.exit(2);
}
const work = mkdtempSync(join(tmpdir(), 'polychrome-shot-'));
const args = ['serve', ...(mesh ? [mesh] : []), ...(scribbles ? ['--scribbles', scribbles] : []),
  '--port', '0', '--session-dir', join(work, 'session'), '--quiet'];
const server = spawn(binary, args, { stdio: ['ignore', 'pipe', 'inherit'] });
const url = await new Promise((res) => createInterface({ input: server.stdout }).once('line', res));
const context = await chromium.launchPersistentContext(join(work, 'profile'), {
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium', headless: true, viewport: { width: 960, height: 600 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking',
    '--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
try {
  const page = context.pages()[0] || await context.newPage();
  await page.goto(url);
  await page.waitForSelector('body[data-loaded="1"]', { timeout: 120000 });
  await page.waitForSelector('body[data-state="ready"]', { timeout: 300000 });
  await page.evaluate(() => window.polychrome.busy);
  await page.waitForTimeout(1500);
  await page.screenshot({ path: out });
  console.log(`wrote ${out}`);
} finally {
  await context.close();
  server.kill('SIGINT');
  rmSync(work, { recursive: true, force: true });
}
