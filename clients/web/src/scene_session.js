// The client's model of one scene on the server: the figure (figure.describe), the latest frame
// (from the `frame` subscription, with every segment's world pose), the behaviours and the user
// constraints. It resyncs after every (re)connection — describe again when the server's
// session_id changed, then scene.get and a new frames.subscribe — and refreshes behaviours and
// constraints when another client edits the scene (scene.changed). Edits go through edit(), which
// reports errors to the onError callback and refreshes the state the edit may have changed.

export const kFrameFields = ['root', 'q', 'com', 'balance', 'support_polygon', 'solve', 'segments'];
export const kFrameHz = 60;

export class SceneSession {
  /// `connection`: a Connection; `sceneId`: the scene to work on.
  constructor(connection, sceneId = 'default') {
    this.conn = connection;
    this.sceneId = sceneId;
    this.figure = null;       // figure.describe result, plus lookups (see _indexFigure)
    this.frame = null;        // the last frame notification's params
    this.frameCount = 0;      // frames received since the page loaded
    this.behaviors = null;    // behavior.get result
    this.constraints = [];    // constraint.list result
    this.rev = 0;             // the scene's revision as last seen
    this.undo = 0;            // undo steps available (scene.get)
    this.redo = 0;
    this.sessionId = null;    // server session the figure was described in
    this.subscription = null; // frames subscription id
    this.synced = false;      // figure, state and subscription are current
    this.onError = (error) => console.error(error);
    this._listeners = new Map();
    this._refreshTimer = null;
    this._syncing = null;
    connection.on('hello', (hello) => this._resync(hello));
    connection.on('frame', (f) => this._onFrame(f));
    connection.on('scene.changed', (c) => this._onChanged(c));
    connection.on('state', (s) => {
      if (s !== 'open') {
        this.synced = false;
        this.subscription = null;
        this._emit('sync', false);
      }
    });
  }

  on(name, fn) {
    if (!this._listeners.has(name)) this._listeners.set(name, new Set());
    this._listeners.get(name).add(fn);
    return () => this._listeners.get(name).delete(fn);
  }

  _emit(name, value) {
    for (const fn of this._listeners.get(name) || []) {
      try {
        fn(value);
      } catch (e) {
        console.error(`listener of '${name}' failed`, e);
      }
    }
  }

  async _resync(hello) {
    const sessionChanged = hello.session_id !== this.sessionId;
    const run = async () => {
      try {
        if (this.figure === null || sessionChanged) {
          const fig = await this.conn.request('figure.describe', {scene: this.sceneId});
          this.figure = indexFigure(fig);
          this.sessionId = hello.session_id;
          this._emit('figure', this.figure);
        }
        const scene = await this.conn.request('scene.get', {scene: this.sceneId});
        this._applyScene(scene);
        const sub = await this.conn.request('frames.subscribe',
                                            {scene: this.sceneId, max_hz: kFrameHz, fields: kFrameFields});
        this.subscription = sub.subscription;
        this.synced = true;
        this._emit('sync', true);
      } catch (e) {
        this.onError(e);
      }
    };
    this._syncing = run();
    await this._syncing;
  }

  _applyScene(scene) {
    this.rev = scene.rev;
    this.undo = scene.undo ?? 0;
    this.redo = scene.redo ?? 0;
    this.behaviors = scene.behaviors;
    this.constraints = scene.constraints || [];
    if (scene.frame) this._mergeFrame(scene.frame);
    this._emit('behaviors', this.behaviors);
    this._emit('constraints', this.constraints);
    this._emit('scene', scene);
  }

  // A frame from a response carries everything but the segments: keep the last ones until the
  // subscription's frame (always sent after an edit) replaces them.
  _mergeFrame(frame) {
    if (this.frame && !frame.segments && this.frame.segments) {
      frame = {...frame, segments: this.frame.segments};
    }
    this.frame = frame;
    if (frame.rev !== undefined && frame.rev > this.rev) this.rev = frame.rev;
  }

  _onFrame(frame) {
    if (frame.scene !== this.sceneId) return;
    if (this.subscription !== null && frame.subscription !== this.subscription) return;
    this.frameCount += 1;
    this._mergeFrame(frame);
    this._emit('frame', this.frame);
  }

  _onChanged(change) {
    if (change.scene !== this.sceneId) return;
    if (change.what === 'scene.delete') {
      this.onError(new Error(`scene '${this.sceneId}' was deleted by another client`));
      return;
    }
    if (change.rev > this.rev) this.rev = change.rev;
    this.scheduleRefresh();
  }

  /// Re-reads behaviours, constraints and the undo counts soon (coalesced).
  scheduleRefresh(delayMs = 60) {
    if (this._refreshTimer !== null) return;
    this._refreshTimer = setTimeout(() => {
      this._refreshTimer = null;
      this.refresh();
    }, delayMs);
  }

  async refresh() {
    if (!this.conn.isOpen) return;
    try {
      this._applyScene(await this.conn.request('scene.get', {scene: this.sceneId}));
    } catch (e) {
      this.onError(e);
    }
  }

  /// A request on this scene; on success refreshes the state (unless `refresh` is false) and
  /// returns the result; on failure reports the error and returns null (or rethrows with
  /// `rethrow`).
  async edit(method, params = {}, {refresh = true, rethrow = false} = {}) {
    try {
      const result = await this.conn.request(method, {scene: this.sceneId, ...params});
      if (result && result.frame) this._mergeFrame(result.frame);
      if (result && result.rev !== undefined && result.rev > this.rev) this.rev = result.rev;
      if (refresh) this.scheduleRefresh(0);
      return result;
    } catch (e) {
      this.onError(e);
      if (rethrow) throw e;
      return null;
    }
  }

  /// A read on this scene (no refresh), errors reported as for edit().
  async read(method, params = {}) {
    try {
      return await this.conn.request(method, {scene: this.sceneId, ...params});
    } catch (e) {
      this.onError(e);
      return null;
    }
  }

  /// The user constraint on `site` (a position or pose goal), or null.
  constraintOn(site) {
    return this.constraints.find(
               (c) => c.site === site && (c.kind === 'position' || c.kind === 'pose')) || null;
  }

  /// Balanced: the COM projection is inside the support polygon.
  get balanced() {
    return !!(this.frame && this.frame.balance && this.frame.balance.inside);
  }
}

/// Adds lookups to a figure.describe result: segmentIndex, siteByName, childJoints (per segment,
/// the joints it is the parent of), dofIndex.
export function indexFigure(fig) {
  const segmentIndex = new Map(fig.segments.map((s, i) => [s.name, i]));
  const siteByName = new Map(fig.sites.map((s) => [s.name, s]));
  const childJoints = fig.segments.map(() => []);
  for (const j of fig.joints) {
    const p = segmentIndex.get(j.parent);
    if (p !== undefined) childJoints[p].push(j);
  }
  const sitesOn = fig.segments.map(() => []);
  for (const s of fig.sites) {
    const i = segmentIndex.get(s.segment);
    if (i !== undefined) sitesOn[i].push(s);
  }
  const dofIndex = new Map((fig.dof_order || []).map((n, i) => [n, i]));
  return {...fig, segmentIndex, siteByName, childJoints, sitesOn, dofIndex};
}
