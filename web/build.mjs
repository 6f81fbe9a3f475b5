// Bundles the report's front end into one script and one style sheet
// (OUTDIR/report.js, OUTDIR/report.css), which cmake/report.cmake embeds in
// the hitchpilot binary. Minified, no source maps, no timestamps: the same
// sources give the same bytes, so reports are reproducible.
//   node build.mjs --outdir DIR
import * as esbuild from 'esbuild';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const at = process.argv.indexOf('--outdir');
if (at < 0 || !process.argv[at + 1]) {
  console.error('usage: node build.mjs --outdir DIR');
  process.exit(2);
}
const outdir = path.resolve(process.argv[at + 1]);

// uPlot's MIT licence asks for its notice in every copy, and each report is one.
const uplotPackage = JSON.parse(fs.readFileSync(path.join(here, 'node_modules/uplot/package.json'), 'utf8'));
const uplotLicence = fs.readFileSync(path.join(here, 'node_modules/uplot/LICENSE'), 'utf8').trim();
const banner = `/*! hitchpilot report viewer. Includes uPlot ${uplotPackage.version}:\n${uplotLicence.replaceAll('*/', '* /')}\n*/`;

await esbuild.build({
  absWorkingDir: here,
  entryPoints: { report: 'src/main.js' },
  bundle: true,
  minify: true,
  format: 'iife',
  // Browsers of the last few years; nothing newer is needed.
  target: ['es2020'],
  banner: { js: banner },
  legalComments: 'eof',
  sourcemap: false,
  outdir,
  logLevel: 'warning',
});
