// node viewer_test.mjs PAGE.html SCREENSHOT.png — opens the viewer in headless Chromium and checks
// that it loads without fetching anything, that the canvas is not blank (pixels of the
// screenshot) and that the animation clock advances. Exits 77 (skipped) without Chromium.
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { PNG } from 'pngjs';
import puppeteer from 'puppeteer-core';

const [page_file, shot] = process.argv.slice(2);
const chromium = ['/usr/bin/chromium', '/usr/bin/chromium-browser'].find(p => fs.existsSync(p));
if (!chromium) {
  console.log('SKIP: no Chromium (apt-get install chromium); the viewer was not opened');
  process.exit(77);
}
const fail = m => { console.error('FAIL: ' + m); process.exitCode = 1; };
const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'inhabit-viewer-chromium-'));
const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  args: ['--headless=new', '--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', `--user-data-dir=${profile}`, '--enable-unsafe-swiftshader',
    '--use-angle=swiftshader', '--window-size=1200,800'],
});
try {
  const page = await browser.newPage();
  await page.setViewport({ width: 1200, height: 800 });
  const fetched = [];
  page.on('request', r => { if (!/^(file|data|blob):/.test(r.url())) fetched.push(r.url()); });
  const errors = [];
  page.on('pageerror', e => errors.push(e.message));
  await page.goto('file://' + path.resolve(page_file));
  await page.waitForFunction(() => window.inhabitViewer && (window.inhabitViewer.ready || window.inhabitViewer.error),
    { timeout: 60000 });
  const state = await page.evaluate(() => ({ error: window.inhabitViewer.error, duration: window.inhabitViewer.duration,
    frames: window.inhabitViewer.frames, t: window.inhabitViewer.played }));
  if (state.error) fail('the viewer reported: ' + state.error);
  if (errors.length) fail('page errors: ' + errors.join('; '));
  if (fetched.length) fail('the page fetched: ' + fetched.join(', '));
  if (!(state.duration > 0)) fail('no animation');
  await new Promise(r => setTimeout(r, 800));
  const t2 = await page.evaluate(() => window.inhabitViewer.played);
  if (!(t2 > state.t)) fail(`the animation clock did not advance (${state.t} → ${t2})`);
  const png = PNG.sync.read(Buffer.from(await page.screenshot({ path: shot, type: "png" })));
  // Not blank: pixels unlike the background (#f2f1ee), in many colours.
  let differ = 0;
  const colours = new Set();
  for (let i = 0; i < png.data.length; i += 4) {
    const [r, g, b] = [png.data[i], png.data[i + 1], png.data[i + 2]];
    if (Math.abs(r - 0xf2) + Math.abs(g - 0xf1) + Math.abs(b - 0xee) > 40) ++differ;
    colours.add((r >> 3) << 10 | (g >> 3) << 5 | (b >> 3));
  }
  const share = differ / (png.width * png.height);
  if (share < 0.05) fail(`the canvas is blank: ${(share * 100).toFixed(1)} % of pixels differ from the background`);
  if (colours.size < 50) fail(`only ${colours.size} colours on screen`);
  console.log(`viewer: ${state.frames} frames, ${state.duration.toFixed(2)} s; animation clock advanced ${(t2 - state.t).toFixed(3)} s in 0.8 s; ` +
    `${(share * 100).toFixed(1)} % of pixels drawn in ${colours.size} colours; nothing fetched; screenshot ${shot}`);
} finally {
  await browser.close();
  fs.rmSync(profile, { recursive: true, force: true });
}
