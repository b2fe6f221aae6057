// Drives a Looking Glass Bridge (the mock) with Looking Glass's own client, bridge.js
// (@lookingglass/bridge). Unchanged library: its fixed base URL http://localhost:33334/ is
// pointed at the mock (H2L_BRIDGE_URL) by a fetch that swaps that one prefix. `window` is
// defined as in a browser, with a WebSocket as a browser has (the `ws` package's, as Node 20
// has none built in), whose fixed ws://localhost:9724/event_source is pointed at the mock's
// event stream (H2L_BRIDGE_WS). H2L_NO_WEBSOCKET=1 leaves WebSocket out (bridge.js then
// skips its event stream). Prints one JSON line per step; exit code 0 when it ran through.
'use strict';
const path = require('path');

const FIXED = 'http://localhost:33334/';
const target = process.env.H2L_BRIDGE_URL.replace(/\/?$/, '/');
const realFetch = globalThis.fetch;
globalThis.fetch = (url, options) =>
  realFetch(String(url).startsWith(FIXED) ? target + String(url).slice(FIXED.length) : url, options);
globalThis.window = globalThis;
const FIXED_WS = 'ws://localhost:9724/event_source';
const sockets = []; // the event-stream sockets bridge.js opened
if (process.env.H2L_NO_WEBSOCKET !== '1') {
  const RealWebSocket = require(require.resolve('ws', { paths: [process.env.H2L_NODE_MODULES] }));
  class Redirected extends RealWebSocket {
    constructor(url, protocols, options) {
      super(url === FIXED_WS && process.env.H2L_BRIDGE_WS ? process.env.H2L_BRIDGE_WS : url, protocols, options);
      sockets.push(this);
    }
  }
  // defineProperty: Node 22's own global WebSocket is replaced too (the same class on every Node)
  Object.defineProperty(globalThis, 'WebSocket', { value: Redirected, writable: true, configurable: true });
} else {
  delete globalThis.WebSocket;
}

const { BridgeClient, hologramFactory } = require(path.join(process.env.H2L_NODE_MODULES, '@lookingglass/bridge'));
const log = (o) => console.log(JSON.stringify(o));
const quilts = JSON.parse(process.env.H2L_QUILTS); // [{uri, rows, columns, aspect, viewCount}]

async function main() {
  const client = BridgeClient.getInstance();
  client.setVerbosity(0);
  const connected = await client.connect();
  log({ step: 'connect', success: connected.success, version: connected.response.version, orchestration: connected.response.orchestration });
  // bridge.js opens its event stream from connect() without awaiting it: wait until the
  // stream is open, or has failed and bridge.js has disconnected itself, as a page that
  // casts a moment later would see it (else the test would race the socket's outcome)
  for (let i = 0; i < 250 && globalThis.WebSocket; i++) {
    if (sockets.length && sockets.every((s) => s.readyState === 1)) break;
    if (sockets.some((s) => s.readyState === 3) && !client.isConnected) break;
    await new Promise((r) => setTimeout(r, 20));
  }
  const heard = []; // what the library's own event handlers receive
  const playing = [];
  if (globalThis.WebSocket) {
    await client.addEventListener('All Events', (e) => heard.push(e.payload.value.event.value));
    await client.addEventListener('New Item Playing', (e) => playing.push({
      playlist: e.payload.value.playlist_name.value, index: e.payload.value.index.value, orchestration: e.orchestration.value,
    }));
  }
  const displays = await client.getDisplays();
  log({ step: 'getDisplays', success: displays.success, displays: displays.response });
  for (const [i, q] of quilts.entries()) {
    const hologram = hologramFactory({ uri: q.uri, type: 'quilt', settings: { rows: q.rows, columns: q.columns, aspect: q.aspect, viewCount: q.viewCount } });
    const cast = await client.cast(hologram);
    log({ step: 'cast', index: i, success: cast.success, playlists: client.playlists.map((p) => p.name) });
  }
  await new Promise((r) => setTimeout(r, 200)); // cast deletes the previous playlist without awaiting it
  const shown = await client.showWindow(true);
  log({ step: 'showWindow', success: shown.success });
  for (const name of ['play', 'pause', 'next']) {
    const res = await client[name]();
    log({ step: name, success: res.success, status: res.response && res.response.status.value });
  }
  for (let i = 0; i < 100 && globalThis.WebSocket && !heard.includes('Transport Control Next'); i++) {
    await new Promise((r) => setTimeout(r, 50)); // the events of the last call are on their way
  }
  log({ step: 'events', heard, playing, connected: client.isConnected });
  const bye = await client.disconnect();
  log({ step: 'disconnect', success: bye.success });
}
main().catch((err) => { log({ step: 'threw', message: String(err && err.stack) }); process.exit(1); });
