// node live_test.mjs BIN_DIR SCENE.json DOMAIN — the live bridge end to end: inhabitd, the bridge
// (inhabit-view --live) and a request from the inhabit CLI as separate processes; the page in
// headless Chromium must receive the frames while they are synthesized and play them. Exits 77
// (skipped) without Chromium.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import puppeteer from 'puppeteer-core';

const [bin, scene, domain] = process.argv.slice(2);
const chromium = ['/usr/bin/chromium', '/usr/bin/chromium-browser'].find(p => fs.existsSync(p));
if (!chromium) {
  console.log('SKIP: no Chromium (apt-get install chromium)');
  process.exit(77);
}
const children = [];
const run = (cmd, args) => {
  const p = spawn(path.join(bin, cmd), args, { stdio: ['ignore', 'pipe', 'pipe'] });
  p.output = '';
  p.stdout.on('data', d => { p.output += d; });
  p.stderr.on('data', d => { p.output += d; });
  children.push(p);
  return p;
};
const until = async (what, test, ms) => {
  const end = Date.now() + ms;
  while (Date.now() < end) {
    const v = await test();
    if (v) return v;
    await new Promise(r => setTimeout(r, 50));
  }
  throw new Error('timed out waiting for ' + what);
};
const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'inhabit-live-chromium-'));
let browser = null;
let failed = false;
try {
  run('inhabitd', ['--domain', domain, '--scene-root', path.dirname(scene), '--preload', path.basename(scene)]);
  const bridge = run('inhabit-view', ['--scene', scene, '--live', 'live-test', '--domain', domain, '--port', '0']);
  const url = await until('the bridge', () => (bridge.output.match(/serving (http:\/\/\S+)/) || [])[1], 60000);
  browser = await puppeteer.launch({
    executablePath: chromium, headless: true,
    args: ['--headless=new', '--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync', `--user-data-dir=${profile}`, '--enable-unsafe-swiftshader',
      '--use-angle=swiftshader', '--window-size=1000,700'],
  });
  const page = await browser.newPage();
  await page.setViewport({ width: 1000, height: 700 });
  await page.goto(url);
  await page.waitForFunction(() => window.inhabitViewer && window.inhabitViewer.ready, { timeout: 60000 });
  const submit = run('inhabit', ['--domain', domain, 'synth', '--scene', path.basename(scene), '--start', '3,0.4',
    '--task', 'walk_to:5.5,4.5', '--task', 'walk_to:0.6,4.5', '--id', 'live-test', '--quiet']);
  await page.waitForFunction(() => window.inhabitViewer.live.received > 20, { timeout: 60000 });
  const first = await page.evaluate(() => ({ received: window.inhabitViewer.live.received, played: window.inhabitViewer.played }));
  await until('the request', () => submit.exitCode !== null, 120000);
  if (submit.exitCode !== 0) throw new Error('inhabit synth failed: ' + submit.output);
  const frames = Number((submit.output.match(/(\d+) frames \(/) || [])[1]);
  await page.waitForFunction(n => window.inhabitViewer.live.done && window.inhabitViewer.live.received === n,
    { timeout: 30000 }, frames);
  await new Promise(r => setTimeout(r, 500));
  const last = await page.evaluate(() => ({ received: window.inhabitViewer.live.received, played: window.inhabitViewer.played,
    status: window.inhabitViewer.live.status }));
  if (!(last.played > first.played)) throw new Error('the live body did not move');
  console.log(`live: the page had ${first.received} frames while the request was running, all ${last.received} at the end ` +
    `(${last.status}); played ${last.played.toFixed(2)} s of motion`);
} catch (e) {
  failed = true;
  console.error('FAIL: ' + e.message);
  for (const c of children) console.error(`--- ${c.spawnargs.join(' ')}\n${c.output}`);
} finally {
  if (browser) await browser.close();
  for (const c of children) if (c.exitCode === null) c.kill('SIGTERM');
  fs.rmSync(profile, { recursive: true, force: true });
}
process.exit(failed ? 1 : 0);
