// The connection to a Stance server: JSON-RPC 2.0 over one WebSocket (subprotocol `stance.v1`,
// protocol/PROTOCOL.md). Requests return promises; notifications are dispatched to listeners by
// method name. When the socket closes, every pending request is rejected and the connection
// reconnects by itself with an exponential backoff (0.5 s doubling up to 5 s); listeners of
// `hello` see each new `server.hello` and decide whether to resync (SceneSession does).

export const SUBPROTOCOL = 'stance.v1';

/// A JSON-RPC error answered by the server (or a local failure: code 0).
export class RpcError extends Error {
  constructor(method, error) {
    super(error.message || 'request failed');
    this.name = 'RpcError';
    this.method = method;
    this.code = error.code ?? 0;
    this.data = error.data ?? null;
  }
  /// The field path the server named (`data.field`), or ''.
  get field() {
    return this.data && typeof this.data.field === 'string' ? this.data.field : '';
  }
}

/// The WebSocket URL of the page's own server, honouring `?server=` and `?token=` in the page URL.
export function defaultUrl(location = window.location) {
  const query = new URLSearchParams(location.search);
  let url = query.get('server');
  if (!url) {
    const scheme = location.protocol === 'https:' ? 'wss' : 'ws';
    url = `${scheme}://${location.host}/ws`;
  }
  const token = query.get('token');
  if (token) url += (url.includes('?') ? '&' : '?') + 'token=' + encodeURIComponent(token);
  return url;
}

const kMinBackoffMs = 500;
const kMaxBackoffMs = 5000;
const kRequestTimeoutMs = 15000;

export class Connection {
  /// `url`: the server's WebSocket URL. Call connect() to start.
  constructor(url) {
    this.url = url;
    this.state = 'idle';  // idle | connecting | open | reconnecting | closed
    this.hello = null;    // the last server.hello params
    this.lastError = '';  // why the last socket closed, for the status panel
    this.retryAt = 0;     // ms timestamp of the next reconnect attempt (reconnecting)
    this.attempts = 0;    // failed attempts since the last successful open
    this.latencyMs = NaN; // round trip of the last answered request
    this._ws = null;
    this._nextId = 1;
    this._pending = new Map();  // id -> {resolve, reject, method, sent, timer}
    this._listeners = new Map();  // event or notification method -> Set(fn)
    this._retryTimer = null;
    this._stopped = false;
  }

  /// Subscribes `fn` to an event: 'state' (state), 'hello' (params), or a notification method
  /// ('frame', 'scene.changed', ...) with its params. Returns an unsubscribe function.
  on(name, fn) {
    if (!this._listeners.has(name)) this._listeners.set(name, new Set());
    this._listeners.get(name).add(fn);
    return () => this._listeners.get(name).delete(fn);
  }

  _emit(name, value) {
    const set = this._listeners.get(name);
    if (!set) return;
    for (const fn of [...set]) {
      try {
        fn(value);
      } catch (e) {
        console.error(`listener of '${name}' failed`, e);
      }
    }
  }

  _setState(state) {
    if (this.state === state) return;
    this.state = state;
    this._emit('state', state);
  }

  get isOpen() {
    return this.state === 'open' && this._ws !== null && this._ws.readyState === WebSocket.OPEN;
  }

  connect() {
    this._stopped = false;
    clearTimeout(this._retryTimer);
    this._retryTimer = null;
    this._setState(this.attempts === 0 && this.hello === null ? 'connecting' : 'reconnecting');
    let ws;
    try {
      ws = new WebSocket(this.url, SUBPROTOCOL);
    } catch (e) {
      this.lastError = String(e.message || e);
      this._scheduleRetry();
      return;
    }
    this._ws = ws;
    ws.onopen = () => {
      if (ws !== this._ws) return;
      this.attempts = 0;
      this.lastError = '';
    };
    ws.onmessage = (event) => {
      if (ws === this._ws) this._receive(event.data);
    };
    ws.onerror = () => {
      if (ws === this._ws) this.lastError = 'connection error';
    };
    ws.onclose = (event) => {
      if (ws !== this._ws) return;
      this._ws = null;
      if (event.code !== 1000 && event.code !== 1005) {
        this.lastError = `closed (${event.code}${event.reason ? ': ' + event.reason : ''})`;
      } else if (!this.lastError) {
        this.lastError = 'closed';
      }
      this._failPending(new RpcError('', {code: 0, message: 'connection lost'}));
      if (this._stopped) {
        this._setState('closed');
      } else {
        this._scheduleRetry();
      }
    };
  }

  /// Closes for good (no reconnect).
  close() {
    this._stopped = true;
    clearTimeout(this._retryTimer);
    if (this._ws) this._ws.close(1000, 'client closed');
    this._setState('closed');
  }

  /// Drops the socket as if the network failed (the reconnect logic takes over); for tests and
  /// the "reconnect now" button.
  reconnectNow() {
    if (this._ws) {
      this._ws.close(4000, 'reconnect');
    } else {
      this.connect();
    }
  }

  _scheduleRetry() {
    this.attempts += 1;
    const delay = Math.min(kMaxBackoffMs, kMinBackoffMs * 2 ** Math.min(this.attempts - 1, 4));
    this.retryAt = Date.now() + delay;
    this._setState('reconnecting');
    clearTimeout(this._retryTimer);
    this._retryTimer = setTimeout(() => this.connect(), delay);
  }

  _failPending(error) {
    for (const [, p] of this._pending) {
      clearTimeout(p.timer);
      const e = new RpcError(p.method, {code: error.code, message: error.message});
      p.reject(e);
    }
    this._pending.clear();
  }

  _receive(text) {
    let msg;
    try {
      msg = JSON.parse(text);
    } catch (e) {
      console.error('not JSON from the server', text);
      return;
    }
    if (msg.id !== undefined && msg.id !== null && (msg.result !== undefined || msg.error)) {
      const p = this._pending.get(msg.id);
      if (!p) return;
      this._pending.delete(msg.id);
      clearTimeout(p.timer);
      this.latencyMs = performance.now() - p.sent;
      if (msg.error) {
        p.reject(new RpcError(p.method, msg.error));
      } else {
        p.resolve(msg.result);
      }
      return;
    }
    if (typeof msg.method === 'string') {
      if (msg.method === 'server.hello') {
        this.hello = msg.params || {};
        this._setState('open');
        this._emit('hello', this.hello);
        return;
      }
      this._emit(msg.method, msg.params || {});
    }
  }

  /// Sends a request; resolves with its result, rejects with an RpcError.
  request(method, params = {}) {
    if (!this.isOpen) {
      return Promise.reject(new RpcError(method, {code: 0, message: 'not connected'}));
    }
    const id = this._nextId++;
    return new Promise((resolve, reject) => {
      const timer = setTimeout(() => {
        if (this._pending.delete(id)) {
          reject(new RpcError(method, {code: 0, message: `no answer within ${kRequestTimeoutMs / 1000} s`}));
        }
      }, kRequestTimeoutMs);
      this._pending.set(id, {resolve, reject, method, sent: performance.now(), timer});
      this._ws.send(JSON.stringify({jsonrpc: '2.0', id, method, params}));
    });
  }

  /// Sends a notification (no answer, not even an error). Returns whether it was sent.
  notify(method, params = {}) {
    if (!this.isOpen) return false;
    this._ws.send(JSON.stringify({jsonrpc: '2.0', method, params}));
    return true;
  }

  /// Requests waiting for their answer.
  get pendingCount() {
    return this._pending.size;
  }
}
