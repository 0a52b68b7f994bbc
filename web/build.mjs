// Builds the app into dist/: one bundle (three.js and three-mesh-bvh included, no CDN) plus
// the page and its stylesheet. `node build.mjs` (npm run build).
import { build } from 'esbuild';
import { copyFileSync, mkdirSync, rmSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const dist = join(here, 'dist');
rmSync(dist, { recursive: true, force: true });
mkdirSync(dist, { recursive: true });
// The app, and the worker that builds the bounds tree (its own bundle, loaded as bvh-worker.js).
for (const [entry, out] of [['main.js', 'app.js'], ['bvh-worker.js', 'bvh-worker.js']])
  await build({
    entryPoints: [join(here, 'src', entry)],
    bundle: true,
    format: 'esm',
    target: 'es2020',
    minify: true,
    legalComments: 'linked',
    outfile: join(dist, out),
    logLevel: 'warning',
  });
for (const f of ['index.html', 'style.css']) copyFileSync(join(here, 'src', f), join(dist, f));
console.log(`web: built ${dist}`);
