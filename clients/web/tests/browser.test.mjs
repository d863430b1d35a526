#!/usr/bin/env node
// The viewer in a real browser: starts stance-server on a free port with a temporary data
// directory, serving the built viewer (dist/), loads it in Debian's Chromium driven by
// playwright-core, and checks, through the server (its own WebSocket connection, not the
// viewer's), that:
//   1. the page connects, describes the figure and draws it with WebGL;
//   2. dragging the right-hand handle with real mouse events moves the right hand (and the
//      goal it leaves), leaves both feet where they were, and does not orbit the camera;
//   3. a bad request shows an error toast with the server's message and field;
//   4. the viewer reconnects and resyncs after its socket drops;
//   5. a screenshot of the 3D view is not blank (decoded and measured here);
//   6. "+ Action" makes a reach action of the drag; after a reset, playing the timeline brings
//      the hand back to the action's target while the feet stay planted.
// Exit code 0 = every check passed, 1 = a check failed, 2 = bad usage or setup.
//
// Usage: node tests/browser.test.mjs [--server PATH] [--chromium PATH] [--dist DIR] [--out DIR]
//   --server    stance-server binary (default: $STANCE_SERVER, else
//               ../../build-test/server/stance-server from this directory)
//   --chromium  browser (default: $CHROMIUM, else /usr/bin/chromium)
//   --dist      the built viewer (default: ../dist)
//   --out       where the screenshot and logs go (default: a new temporary directory)

import {spawn} from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import {fileURLToPath} from 'node:url';
import zlib from 'node:zlib';

import {chromium} from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const webDir = path.resolve(here, '..');

// ---- arguments ----

function parseArgs(argv) {
  const out = {
    server: process.env.STANCE_SERVER || path.resolve(webDir, '../../build-test/server/stance-server'),
    chromium: process.env.CHROMIUM || '/usr/bin/chromium',
    dist: path.join(webDir, 'dist'),
    out: '',
  };
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    const value = () => {
      if (i + 1 >= argv.length) usage(`${a} needs a value`);
      return argv[++i];
    };
    if (a === '--server') out.server = value();
    else if (a === '--chromium') out.chromium = value();
    else if (a === '--dist') out.dist = value();
    else if (a === '--out') out.out = value();
    else if (a === '-h' || a === '--help') usage('');
    else if (!a.startsWith('-')) out.server = a;
    else usage(`unknown option ${a}`);
  }
  return out;
}

function usage(problem) {
  if (problem) console.error(`browser test: ${problem}`);
  console.error('usage: node tests/browser.test.mjs [--server PATH] [--chromium PATH] ' +
                '[--dist DIR] [--out DIR]');
  process.exit(2);
}

// The Chromium flags (DEVELOPERS.md, "Browser tests"): headless without a sandbox or GPU, no
// network of its own; WebGL through SwiftShader (software), which --disable-gpu would otherwise
// turn off.
export const kChromiumArgs = [
  '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
];

// ---- small helpers ----

let failures = 0;
const log = (...a) => console.log('  ', ...a);
function check(ok, what, detail = '') {
  if (ok) {
    console.log(`ok   ${what}${detail ? ` (${detail})` : ''}`);
  } else {
    failures += 1;
    console.log(`FAIL ${what}${detail ? ` (${detail})` : ''}`);
  }
  return ok;
}

function fatal(message) {
  console.log(`FAIL ${message}`);
  throw new Error(message);
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.unref();
    s.on('error', reject);
    s.listen(0, '127.0.0.1', () => {
      const {port} = s.address();
      s.close(() => resolve(port));
    });
  });
}

function httpGet(url) {
  return new Promise((resolve) => {
    const req = http.get(url, (res) => {
      res.resume();
      resolve(res.statusCode);
    });
    req.on('error', () => resolve(0));
    req.setTimeout(1000, () => {
      req.destroy();
      resolve(0);
    });
  });
}

async function waitFor(what, fn, timeoutMs = 20000, everyMs = 100) {
  const until = Date.now() + timeoutMs;
  let last;
  while (Date.now() < until) {
    last = await fn();
    if (last) return last;
    await sleep(everyMs);
  }
  fatal(`timed out after ${timeoutMs / 1000} s waiting for ${what}`);
  return last;
}

const dist3 = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
const fmtv = (p) => `[${p.map((x) => x.toFixed(3)).join(', ')}]`;

// ---- PNG decoding (8-bit greyscale/RGB/RGBA, not interlaced: what Chromium writes) ----

export function decodePng(buf) {
  const sig = Buffer.from([137, 80, 78, 71, 13, 10, 26, 10]);
  if (!buf.subarray(0, 8).equals(sig)) throw new Error('not a PNG');
  let pos = 8;
  let width = 0;
  let height = 0;
  let colorType = 0;
  let bitDepth = 0;
  let interlace = 0;
  const idat = [];
  while (pos < buf.length) {
    const len = buf.readUInt32BE(pos);
    const type = buf.toString('ascii', pos + 4, pos + 8);
    const data = buf.subarray(pos + 8, pos + 8 + len);
    if (type === 'IHDR') {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      bitDepth = data[8];
      colorType = data[9];
      interlace = data[12];
    } else if (type === 'IDAT') {
      idat.push(data);
    } else if (type === 'IEND') {
      break;
    }
    pos += 12 + len;
  }
  const channels = {0: 1, 2: 3, 4: 2, 6: 4}[colorType];
  if (bitDepth !== 8 || !channels || interlace !== 0) {
    throw new Error(`unsupported PNG (depth ${bitDepth}, colour type ${colorType}, interlace ${interlace})`);
  }
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  const out = Buffer.alloc(width * height * 4);
  const prev = Buffer.alloc(stride);
  const line = Buffer.alloc(stride);
  for (let y = 0; y < height; ++y) {
    const filter = raw[y * (stride + 1)];
    const src = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; ++x) {
      const a = x >= channels ? line[x - channels] : 0;
      const b = prev[x];
      const c = x >= channels ? prev[x - channels] : 0;
      let v = src[x];
      if (filter === 1) v += a;
      else if (filter === 2) v += b;
      else if (filter === 3) v += (a + b) >> 1;
      else if (filter === 4) {
        const p = a + b - c;
        const pa = Math.abs(p - a);
        const pb = Math.abs(p - b);
        const pc = Math.abs(p - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      line[x] = v & 0xff;
    }
    for (let x = 0; x < width; ++x) {
      const o = (y * width + x) * 4;
      const i = x * channels;
      if (channels >= 3) {
        out[o] = line[i];
        out[o + 1] = line[i + 1];
        out[o + 2] = line[i + 2];
      } else {
        out[o] = out[o + 1] = out[o + 2] = line[i];
      }
      out[o + 3] = channels === 4 ? line[i + 3] : channels === 2 ? line[i + 1] : 255;
    }
    line.copy(prev);
  }
  return {width, height, pixels: out};
}

/// How much of an image is not its dominant colour, and how many distinct colours it has
/// (quantised to 5 bits per channel).
export function imageStats({width, height, pixels}) {
  const counts = new Map();
  for (let i = 0; i < width * height; ++i) {
    const o = i * 4;
    const key = ((pixels[o] >> 3) << 10) | ((pixels[o + 1] >> 3) << 5) | (pixels[o + 2] >> 3);
    counts.set(key, (counts.get(key) || 0) + 1);
  }
  let dominant = 0;
  for (const n of counts.values()) dominant = Math.max(dominant, n);
  return {colors: counts.size, nonDominant: 1 - dominant / (width * height)};
}

// ---- a connection of the test's own, from inside the page (Node 18 has no WebSocket) ----

// Runs in the page: opens a fresh WebSocket to the server, waits for server.hello, sends one
// request and returns {result} or {error}.
async function rpcInPage([url, method, params]) {
  return await new Promise((resolve) => {
    const ws = new WebSocket(url, 'stance.v1');
    const timer = setTimeout(() => {
      ws.close();
      resolve({error: {message: `no answer to ${method} within 10 s`}});
    }, 10000);
    ws.onmessage = (ev) => {
      const msg = JSON.parse(ev.data);
      if (msg.method === 'server.hello') {
        ws.send(JSON.stringify({jsonrpc: '2.0', id: 1, method, params}));
      } else if (msg.id === 1) {
        clearTimeout(timer);
        ws.close();
        resolve(msg.error ? {error: msg.error} : {result: msg.result});
      }
    };
    ws.onerror = () => {
      clearTimeout(timer);
      resolve({error: {message: 'WebSocket error'}});
    };
  });
}

// ---- the test ----

async function main() {
  const args = parseArgs(process.argv.slice(2));
  if (!fs.existsSync(args.server)) usage(`no stance-server at ${args.server} (build it, or pass --server)`);
  if (!fs.existsSync(path.join(args.dist, 'index.html'))) {
    usage(`no built viewer in ${args.dist} (run scripts/build-web.sh or npm run build)`);
  }
  if (!fs.existsSync(args.chromium)) usage(`no Chromium at ${args.chromium} (apt-get install chromium)`);
  const out = args.out || fs.mkdtempSync(path.join(os.tmpdir(), 'stance-web-test-'));
  fs.mkdirSync(out, {recursive: true});
  const dataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'stance-web-data-'));
  const profileDir = fs.mkdtempSync(path.join(os.tmpdir(), 'stance-web-profile-'));
  const port = await freePort();
  const base = `http://127.0.0.1:${port}`;
  const wsUrl = `ws://127.0.0.1:${port}/ws`;
  console.log(`browser test: server ${args.server}, port ${port}, output ${out}`);

  const serverLog = fs.createWriteStream(path.join(out, 'server.log'));
  const server = spawn(args.server, ['--port', String(port), '--static-dir', args.dist,
                                     '--data-dir', dataDir], {stdio: ['ignore', 'pipe', 'pipe']});
  let serverExit = null;
  server.stdout.pipe(serverLog);
  server.stderr.pipe(serverLog);
  server.on('exit', (code, signal) => {
    serverExit = {code, signal};
  });
  let browser = null;
  const pageErrors = [];
  try {
    await waitFor('the server to serve /', async () => {
      if (serverExit) fatal(`stance-server exited (${JSON.stringify(serverExit)}); see ${out}/server.log`);
      return (await httpGet(`${base}/`)) === 200;
    }, 20000, 100);
    check(true, 'server serves the viewer at /');

    // a fresh profile (--user-data-dir) of our own, deleted at the end
    browser = await chromium.launchPersistentContext(profileDir, {
      executablePath: args.chromium, headless: true, args: kChromiumArgs,
      viewport: {width: 1400, height: 900}});
    const page = browser.pages()[0] || await browser.newPage();
    const consoleLines = [];
    page.on('console', (m) => consoleLines.push(`[${m.type()}] ${m.text()}`));
    page.on('pageerror', (e) => pageErrors.push(String(e && e.stack ? e.stack : e)));
    const rpc = async (method, params) => {
      const r = await page.evaluate(rpcInPage, [wsUrl, method, params]);
      if (r.error) fatal(`${method}: ${r.error.message}${r.error.data ? ' ' + JSON.stringify(r.error.data) : ''}`);
      return r.result;
    };

    await page.goto(`${base}/`);
    await waitFor('the viewer to connect, describe the figure and get a frame',
                  () => page.evaluate(() => !!window.stance && window.stance.ready()), 30000);
    check(true, 'viewer connected and synced (figure described, frames with segment poses)');
    const status = await page.textContent('#status');
    check(/Connected/.test(status), 'status shows the connection', status.trim());

    const webgl = await page.evaluate(() => window.stance.webgl);
    if (!check(webgl.ok, 'WebGL available (SwiftShader)', webgl.ok ? webgl.renderer : webgl.reason)) {
      fatal('WebGL is unavailable in this Chromium, so the figure and its handles cannot be drawn ' +
            'or dragged: the rest of the test cannot run (panels did load: ' +
            `${await page.evaluate(() => !!document.querySelector('#behaviour-panel'))})`);
    }
    const segments = await page.evaluate(() => window.stance.figureView.segments.length);
    check(segments === 37, 'figure drawn with a group per segment', `${segments} segments`);

    // ---- drag the right hand ----
    const sites = ['right_palm', 'left_palm', 'left_ball', 'right_ball', 'left_heel', 'right_heel'];
    const before = (await rpc('pose.get', {scene: 'default', sites})).sites;
    const camBefore = await page.evaluate(() => window.stance.cameraPose());
    const at = await page.evaluate(() => window.stance.handleScreen('right_hand'));
    if (!at) fatal('the right-hand handle is not on screen');
    // towards a point 30 cm up and 25 cm out to the right of the hand: a reach out sideways
    const p0 = before.right_palm.position;
    const to = await page.evaluate((p) => window.stance.project(p), [p0[0] - 0.25, p0[1] + 0.3, p0[2]]);
    log(`right-hand handle at (${at.x.toFixed(0)}, ${at.y.toFixed(0)}) px, dragged to (${to.x.toFixed(0)}, ${to.y.toFixed(0)}) px`);
    await page.mouse.move(at.x, at.y);
    await page.mouse.down();
    const steps = 24;
    for (let i = 1; i <= steps; ++i) {  // 24 moves, as a hand would
      await page.mouse.move(at.x + (to.x - at.x) * i / steps, at.y + (to.y - at.y) * i / steps);
      await sleep(16);
    }
    await page.mouse.up();
    await waitFor('the drag to be committed',
                  () => page.evaluate(() => window.stance.handles.dragCount === 1 &&
                                            window.stance.idle()), 10000);
    const after = (await rpc('pose.get', {scene: 'default', sites})).sites;
    const constraints = (await rpc('constraint.list', {scene: 'default'})).constraints;
    const goal = constraints.find((c) => c.site === 'right_palm');
    check(!!goal && goal.kind === 'position', 'the drag made a position goal on right_palm',
          goal ? `goal ${fmtv(goal.target.position)}` : 'none');
    const moved = dist3(before.right_palm.position, after.right_palm.position);
    check(moved > 0.1, 'right hand moved', `${(moved * 100).toFixed(1)} cm, ${fmtv(before.right_palm.position)} -> ${fmtv(after.right_palm.position)}`);
    if (goal) {
      const off = dist3(goal.target.position, after.right_palm.position);
      check(off < 0.02, 'right hand reached its goal', `${(off * 1000).toFixed(1)} mm off`);
    }
    for (const s of ['left_ball', 'right_ball', 'left_heel', 'right_heel']) {
      const d = dist3(before[s].position, after[s].position);
      check(d < 0.003, `${s} did not move`, `${(d * 1000).toFixed(2)} mm`);
    }
    const colour = await page.evaluate(() => ({
      inside: window.stance.session.frame.balance.inside,
      com: window.stance.balanceView.comMaterial.color.getHexString(),
      polygon: window.stance.balanceView.polygonLine.material.color.getHexString(),
      point: window.stance.balanceView.balancePoint.material.color.getHexString()}));
    check(colour.inside && colour.com === '3fbf6f' && colour.polygon === '3fbf6f' &&
          colour.point === '3fbf6f',
          'balanced figure: centre of mass, support polygon and balance point drawn green',
          JSON.stringify(colour));
    const camAfter = await page.evaluate(() => window.stance.cameraPose());
    check(dist3(camBefore.position, camAfter.position) < 1e-6, 'camera did not orbit during the drag');

    // ---- an error toast names the server's message and field ----
    const toastsBefore = await page.evaluate(() => window.stance.toasts());
    await page.evaluate(() => window.stance.session.edit('manipulate.move_com', {position: [0, 'up', 0]}));
    await waitFor('an error toast', () => page.evaluate((n) => window.stance.toasts() > n, toastsBefore), 5000);
    const toastText = await page.innerText('#toasts .toast:last-child');
    check(/position\[1\]/.test(toastText) && /expected a number/i.test(toastText),
          'error toast shows the server message and field', toastText.replace(/\s+/g, ' ').trim());

    // ---- reconnect and resync ----
    const framesBefore = await page.evaluate(() => window.stance.session.frameCount);
    await page.evaluate(() => window.stance.conn.reconnectNow());
    await waitFor('the viewer to reconnect', () => page.evaluate(
        (n) => window.stance.ready() && window.stance.conn.state === 'open', framesBefore), 15000);
    await rpc('manipulate.move_com', {scene: 'default', delta: [0.02, 0, 0]});
    await waitFor('a frame after the reconnect', () => page.evaluate(
        (n) => window.stance.session.frameCount > n, framesBefore), 5000);
    check(true, 'viewer reconnected, resubscribed and receives frames again');

    // ---- screenshot ----
    await sleep(300);
    const shot = path.join(out, 'viewer.png');
    await page.screenshot({path: shot});
    const canvasShot = path.join(out, 'viewport.png');
    await page.locator('#view').screenshot({path: canvasShot});
    const stats = imageStats(decodePng(fs.readFileSync(canvasShot)));
    check(stats.colors > 40 && stats.nonDominant > 0.02, 'screenshot of the 3D view is not blank',
          `${stats.colors} colours, ${(stats.nonDominant * 100).toFixed(1)} % not background; ${shot}`);
    // ---- the balance point moved beyond the toes: the figure is drawn unbalanced (red) ----
    await rpc('manipulate.move_com', {scene: 'default', delta: [0, 0, 0.35]});
    await waitFor('an unbalanced frame', () => page.evaluate(
        () => window.stance.session.frame.balance.inside === false), 5000);
    // The view redraws at the display rate: give it up to 5 s to show that frame.
    const colours = () => page.evaluate(() => ({
      com: window.stance.balanceView.comMaterial.color.getHexString(),
      polygon: window.stance.balanceView.polygonLine.material.color.getHexString(),
      point: window.stance.balanceView.balancePoint.material.color.getHexString()}));
    const allRed = (c) => c.com === 'e0533d' && c.polygon === 'e0533d' && c.point === 'e0533d';
    let red = await colours();
    for (const until = Date.now() + 5000; !allRed(red) && Date.now() < until;) {
      await sleep(100);
      red = await colours();
    }
    check(allRed(red),
          'unbalanced figure: centre of mass, support polygon and balance point drawn red',
          JSON.stringify(red));
    await rpc('scene.undo', {scene: 'default'});
    // ---- timeline: an action from the drag, played after a reset ----
    const caps = await page.evaluate(
        () => window.stance.conn.hello.capabilities.methods);
    const hasTimeline = ['action.list', 'action.create', 'clock.play', 'clock.get'].every((m) => caps.includes(m));
    if (!check(hasTimeline, 'server offers the timeline methods (action.list, action.create, clock.play, clock.get)',
               hasTimeline ? '' : `missing from ${caps.join(', ')}`)) {
      fatal('the timeline part of the test cannot run against this server');
    }
    await page.click('.tl-add');
    await waitFor('the action bar', () => page.evaluate(() => document.querySelectorAll('.tl-bar').length === 1), 5000);
    const tl = await rpc('action.list', {scene: 'default'});
    const action = tl.actions[0];
    check(tl.actions.length === 1 && action.kind === 'reach' && action.site === 'right_palm',
          'timeline holds a reach action on right_palm',
          action ? `${action.kind} ${action.site} ${action.start}-${action.end} s` : 'none');
    const target = action.target.position;
    check(goal && dist3(target, goal.target.position) < 1e-6, 'the action targets the dragged goal', fmtv(target));

    await page.keyboard.press('Shift+R');  // reset: standing rest, no goals
    await waitFor('the reset', async () => {
      const c = (await rpc('constraint.list', {scene: 'default'})).constraints;
      return c.length === 0;
    }, 5000);
    const rest = (await rpc('pose.get', {scene: 'default', sites: ['right_palm']})).sites.right_palm.position;
    check(dist3(rest, target) > 0.1, 'after the reset the hand is away from the target', fmtv(rest));
    await page.click('.tl-play');
    await waitFor('the timeline to play to its end', async () => {
      const g = await rpc('clock.get', {scene: 'default'});
      return g.clock.t >= action.end - 1e-6 && !g.clock.playing;
    }, 15000, 200);
    const played = (await rpc('pose.get', {scene: 'default', sites: ['right_palm', 'left_ball', 'right_ball']})).sites;
    const miss = dist3(played.right_palm.position, target);
    check(miss < 0.02, 'playing the action brought the hand to its target', `${(miss * 1000).toFixed(1)} mm off`);
    for (const s of ['left_ball', 'right_ball']) {
      const d = dist3(before[s].position, played[s].position);
      check(d < 0.003, `${s} stayed planted during playback`, `${(d * 1000).toFixed(2)} mm`);
    }

    await page.screenshot({path: path.join(out, 'viewer-played.png')});
    check(pageErrors.length === 0, 'no uncaught errors in the page', pageErrors.join(' | '));
    fs.writeFileSync(path.join(out, 'console.log'), consoleLines.join('\n') + '\n');
  } catch (e) {
    if (failures === 0) failures = 1;
    console.log(`     ${e.message}`);
    if (pageErrors.length) console.log(`     page errors: ${pageErrors.join(' | ')}`);
  } finally {
    if (browser) await browser.close().catch(() => {});
    if (!serverExit) {
      server.kill('SIGTERM');
      await Promise.race([new Promise((r) => server.on('exit', r)), sleep(5000)]);
      if (!serverExit) server.kill('SIGKILL');
    }
    fs.rmSync(dataDir, {recursive: true, force: true});
    fs.rmSync(profileDir, {recursive: true, force: true});
  }
  console.log(failures === 0 ? 'browser test: all checks passed'
                             : `browser test: ${failures} check(s) failed (logs in ${out})`);
  process.exit(failures === 0 ? 0 : 1);
}

main().catch((e) => {
  console.error(e);
  process.exit(2);
});
