// Sends a drag's stream of values to the server without flooding it, and commits the last value
// on release. Two modes:
//  - 'notify' (goal.move): values go out as JSON-RPC notifications at most every minIntervalMs
//    (the server coalesces moves that arrive during a solve); end() sends the final value as a
//    request, so the release is answered once a solve has included it and it is on disk.
//  - 'request' (manipulate.*): one request in flight at a time, each carrying the newest value
//    (intermediate values are dropped, never queued), at most every minIntervalMs; end() waits
//    for the last one, and sends the final value if it was not the last one sent.
// A `prepare` step (e.g. constraint.add before the first goal.move) runs once before anything is
// sent; values pushed meanwhile are kept (the newest). After a failed send the channel stops.

export class DragChannel {
  /// send(value, final) -> Promise<boolean ok> (a notification resolves at once);
  /// prepare() -> Promise<boolean ok> (optional).
  constructor({send, prepare = null, mode = 'request', minIntervalMs = 16}) {
    this._send = send;
    this._mode = mode;
    this._minInterval = minIntervalMs;
    this._latest = undefined;   // newest value not yet sent
    this._lastSent = undefined; // last value sent
    this._lastSentAt = -Infinity;
    this._inflight = null;
    this._timer = null;
    this._failed = false;
    this._ended = false;
    this.sent = 0;              // values sent (statistics, tests)
    this._ready = prepare ? prepare().then((ok) => {
      if (!ok) this._failed = true;
      return ok;
    }, () => {
      this._failed = true;
      return false;
    }) : Promise.resolve(true);
    this._isReady = prepare === null;
    this._whenReady();
  }

  // Opens the channel once the current _ready settles (unless a later waitFor replaced it).
  _whenReady() {
    const ready = this._ready;
    ready.then(() => {
      if (this._ready !== ready) return;
      this._isReady = true;
      this._pump();
    });
  }

  /// Holds the first send back until `promise` settles (e.g. the clock being frozen).
  waitFor(promise) {
    const ready = this._ready;
    this._isReady = false;
    this._ready = Promise.all([ready, Promise.resolve(promise).catch(() => null)])
                      .then(([ok]) => ok);
    this._whenReady();
  }

  get failed() {
    return this._failed;
  }

  /// The newest value of the drag.
  push(value) {
    if (this._ended) return;
    this._latest = value;
    this._pump();
  }

  _pump() {
    if (!this._isReady || this._failed || this._latest === undefined) return;
    if (this._inflight || this._timer !== null) return;
    const wait = this._lastSentAt + this._minInterval - performance.now();
    if (wait > 0) {
      this._timer = setTimeout(() => {
        this._timer = null;
        this._pump();
      }, wait);
      return;
    }
    const value = this._latest;
    this._latest = undefined;
    this._lastSent = value;
    this._lastSentAt = performance.now();
    this.sent += 1;
    const final = this._mode === 'request' && this._ended;
    const p = Promise.resolve(this._send(value, final)).then((ok) => {
      if (ok === false) this._failed = true;
    }, () => {
      this._failed = true;
    });
    if (this._mode === 'request') {
      this._inflight = p.then(() => {
        this._inflight = null;
        this._pump();
      });
    }
  }

  /// Ends the drag: resolves (true when everything was accepted) once the final value has been
  /// committed by the server.
  async end() {
    this._ended = true;
    const ok = await this._ready;
    if (!ok) return false;
    clearTimeout(this._timer);
    this._timer = null;
    while (this._inflight) await this._inflight;
    if (this._failed) return false;
    const final = this._latest !== undefined ? this._latest : this._lastSent;
    this._latest = undefined;
    if (final === undefined) return true;  // nothing moved
    if (this._mode === 'request' && final === this._lastSent && this.sent > 0) return true;
    this.sent += 1;
    this._lastSent = final;
    try {
      const accepted = await this._send(final, true);
      return accepted !== false;
    } catch (e) {
      return false;
    }
  }
}
