// A WebSocket server from the `ws` package (an independent implementation of RFC 6455)
// that plays Bridge's event stream to one client: it waits for the subscription, then
// sends a small event, one of 100 kB (a 64-bit length), a ping and a fragmented event,
// and closes. Prints {"port"} first, then {"subscribed"} and {"pong"} lines.
'use strict';
const WebSocket = require(require.resolve('ws', { paths: [process.env.H2L_NODE_MODULES] }));
const WebSocketServer = WebSocket.Server; // ws 7's name for it
const log = (o) => console.log(JSON.stringify(o));
const node = (name, type, value) => ({ name, type, value });
const frame = (event, orchestration, fields) => JSON.stringify({
  name: 'event', orchestration: node('orchestration', 'WSTRING', orchestration),
  payload: node('payload', 'VARIANT_MAP', { event: node('event', 'WSTRING', event), ...fields }),
  status: node('status', 'WSTRING', 'Completion'),
});
const wss = new WebSocketServer({ host: '127.0.0.1', port: 0, path: '/event_source' });
wss.on('listening', () => log({ port: wss.address().port }));
wss.on('connection', (ws) => {
  ws.on('pong', () => log({ pong: true }));
  ws.on('message', (data) => {
    const orch = JSON.parse(String(data)).subscribe_orchestration_events;
    log({ subscribed: orch });
    ws.send(frame('Playlist Instance', orch, { name: node('name', 'WSTRING', 'p1') }));
    ws.send(frame('Playlist Insert', orch, { index: node('index', 'UNSIGNED_INT', 0), uri: node('uri', 'WSTRING', 'x'.repeat(100000)) }));
    ws.ping('are you there');
    const text = frame('New Item Playing', orch, { index: node('index', 'UNSIGNED_INT', 0), playlist_name: node('playlist_name', 'WSTRING', 'p1'), tag: node('tag', 'WSTRING', '') });
    const half = Math.floor(text.length / 2);
    ws.send(text.slice(0, half), { fin: false });
    ws.send(text.slice(half), { fin: true });
    setTimeout(() => { ws.close(1000); wss.close(); setTimeout(() => process.exit(0), 200); }, 500);
  });
});
setTimeout(() => process.exit(3), 30000);
