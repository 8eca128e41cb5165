// echosliced's browser viewer: the live MJPEG stream, the status polled once a second, and
// the controls sent as POST /control (docs/protocol.md, "Browser viewer"). Plain JS with no
// libraries: the page is embedded in the daemon and must work with no internet access.
'use strict';

const kStatusPeriodMs = 1000;
// At most this many commands a second: a slider's input events come at the display's rate,
// and each command may cost the daemon a re-render.
const kCommandPeriodMs = 100;
const kStreamRetryMs = 2000;
const kOrbitDegPerPx = 0.4;
const kZoomPerWheelPx = 0.002;  // zoom factor exp(−k · deltaY): wheel up moves closer

const token = new URLSearchParams(location.search).get('token');
const $ = (id) => document.getElementById(id);

// ---- the live image -------------------------------------------------------------------

// /stream.mjpg is read here, part by part, and each JPEG shown in #frame as soon as its
// Content-Length bytes are in. Not <img src="/stream.mjpg">: Chromium shows a multipart part
// only once the next part's headers arrive, so the newest frame would stay unseen until
// another is rendered — forever on a finished survey, or after a control on a still scene.
const frame = $('frame');
const kHeaderEnd = new Uint8Array([13, 10, 13, 10]);

function indexOf(bytes, pattern, from) {
  outer: for (let i = from; i + pattern.length <= bytes.length; ++i) {
    for (let j = 0; j < pattern.length; ++j) {
      if (bytes[i + j] !== pattern[j]) continue outer;
    }
    return i;
  }
  return -1;
}

let shownUrl = null;
function showJpeg(bytes) {
  const url = URL.createObjectURL(new Blob([bytes], {type: 'image/jpeg'}));
  frame.addEventListener('load', () => {
    if (shownUrl) URL.revokeObjectURL(shownUrl);
    shownUrl = url;
  }, {once: true});
  frame.src = url;
}

// Each part's X-Frame-Quality (docs/protocol.md): what the frame-time budget gave up for it.
function describeQuality(header) {
  const q = Object.fromEntries(header.trim().split(/\s+/).map((pair) => pair.split('=')));
  if (q.exact === '1') return q.refining === '1' ? 'exact (the still view, refined)' : 'exact';
  const scale = Number(q.scale);
  const size = scale < 1 ? ` at ${Math.round(scale * 100)} % of each side` : '';
  return `reduced to hold ${q.budget_ms} ms a frame: ${q.planes} planes${size} ` +
         `(level ${q.level}); exact once the view is still`;
}

async function readStream() {
  // The token in the query as well as the header: a plain MJPEG player (VLC, ffplay) of the
  // same URL can only send the query.
  const query = token !== null ? '?' + new URLSearchParams({token}) : '';
  const headers = token !== null ? {'Authorization': `Bearer ${token}`} : {};
  const reply = await fetch('/stream.mjpg' + query, {cache: 'no-store', headers});
  if (!reply.ok || !reply.body) throw new Error(`GET /stream.mjpg: HTTP ${reply.status}`);
  const reader = reply.body.getReader();
  let pending = new Uint8Array(0);
  for (;;) {
    const {done, value} = await reader.read();
    if (done) throw new Error('the stream ended');
    const joined = new Uint8Array(pending.length + value.length);
    joined.set(pending);
    joined.set(value, pending.length);
    pending = joined;
    // Each part: [CRLF] --boundary CRLF, headers, CRLF CRLF, Content-Length bytes of JPEG.
    for (;;) {
      const headerEnd = indexOf(pending, kHeaderEnd, 0);
      if (headerEnd < 0) break;
      const head = new TextDecoder().decode(pending.subarray(0, headerEnd));
      const length = /^content-length:\s*(\d+)/im.exec(head);
      if (!length) throw new Error(`a part of /stream.mjpg without Content-Length: ${head}`);
      const start = headerEnd + kHeaderEnd.length;
      const end = start + Number(length[1]);
      if (pending.length < end) break;
      showJpeg(pending.slice(start, end));
      const quality = /^x-frame-quality:\s*(.*)$/im.exec(head);
      if (quality) $('frame-quality').textContent = describeQuality(quality[1]);
      pending = pending.slice(end);
    }
  }
}

async function streamForever() {
  for (;;) {
    try {
      await readStream();
    } catch (error) {
      // The daemon restarted or the network dropped: try again, as an <img> would not.
      console.warn(`live image: ${error.message}; reconnecting`);
    }
    await new Promise((resolve) => setTimeout(resolve, kStreamRetryMs));
  }
}
streamForever();

// ---- status -----------------------------------------------------------------------------

function formatStatus(s) {
  const parts = [];
  const frames = s.frames || {};
  if (frames.per_s !== undefined) parts.push(`${frames.per_s.toFixed(1)} frames/s`);
  const store = s.store || {};
  if (store.stored !== undefined) {
    parts.push(`scans ${store.stored} stored, ${store.live_scans} live`);
  }
  if (store.newest_scan_time_s) {
    // Scan times are seconds, as the source stamped them: Unix time for live sources and
    // the synthetic survey, the recorded times for a replay, so an age is shown only where
    // it is plausibly live. A clock before 2001 is not a date (a tracker's seconds since it
    // started, as PLUS records them): those are shown as seconds.
    const t = store.newest_scan_time_s;
    if (t < 978307200) {
      parts.push(`newest scan at ${t.toFixed(1)} s (the source's clock)`);
    } else {
      const age = Date.now() / 1000 - t;
      parts.push(`newest scan ${new Date(t * 1000).toISOString().slice(11, 21)} UTC` +
                 (age >= 0 && age < 3600 ? ` (${age.toFixed(1)} s ago)` : ''));
    }
  }
  if (Array.isArray(s.sources)) {
    const rate = s.sources.reduce((sum, source) => sum + (source.accepted_per_s || 0), 0);
    parts.push(`ingest ${rate.toFixed(1)} scans/s`);
  }
  if (frames.scans_without_own_frame !== undefined) {
    parts.push(`${frames.scans_without_own_frame} scans without their own frame`);
  }
  if (s.http) parts.push(`${s.http.clients} HTTP clients`);
  if (s.view) {
    const cut = s.view.near_field_m > 0
      ? `, the first ${s.view.near_field_m < 1 ? (s.view.near_field_m * 1000).toFixed(1) + ' mm'
                                               : s.view.near_field_m.toFixed(1) + ' m'} of each scan left out`
      : '';
    parts.push(`${s.view.modality}${s.view.following ? ', following the track' : ''}${cut}`);
  }
  return parts.join(' · ');
}

// The colour scale of /status "view": the strip over a dark backing (as on the frame), a
// tick where it stops being transparent, the window's ends in the data's units.
function showColourScale(view) {
  const scale = view && view.colour_scale;
  $('colour-scale').hidden = !scale;
  if (!scale) return;
  $('colour-scale-lo').textContent = scale.labels[0];
  $('colour-scale-hi').textContent = scale.labels[1];
  $('colour-scale-units').textContent = scale.units;
  const canvas = $('colour-scale-strip');
  const context = canvas.getContext('2d');
  context.fillStyle = '#1f1f1f';
  context.fillRect(0, 0, canvas.width, canvas.height);
  const n = scale.strip.length;
  for (let x = 0; x < canvas.width; ++x) {
    const [r, g, b, a] = scale.strip[Math.round(x / (canvas.width - 1) * (n - 1))];
    context.fillStyle = `rgba(${Math.round(255 * r)}, ${Math.round(255 * g)}, ` +
                        `${Math.round(255 * b)}, ${a})`;
    context.fillRect(x, 0, 1, canvas.height);
  }
  if (scale.visible_from !== null) {
    const [lo, hi] = scale.window;
    const x = Math.round((scale.visible_from - lo) / (hi - lo) * (canvas.width - 1));
    context.fillStyle = '#ddd';
    context.fillRect(x, 0, 1, canvas.height);
  }
}

async function pollStatus() {
  try {
    const reply = await fetch('/status', {cache: 'no-store'});
    if (!reply.ok) throw new Error(`HTTP ${reply.status}`);
    const s = await reply.json();
    $('status').textContent = formatStatus(s);
    if (s.frames && s.frames.rendered !== undefined) $('frame-count').textContent = s.frames.rendered;
    if (s.controls) applyControls(s.controls, s.view || {});
    showColourScale(s.view);
  } catch (error) {
    $('status').textContent = `no status from the daemon (${error.message}); retrying`;
  }
  setTimeout(pollStatus, kStatusPeriodMs);
}

// ---- commands ---------------------------------------------------------------------------

// Commands wait here and leave one at a time, kCommandPeriodMs apart. A command of the same
// kind as the last one waiting merges into it (newer `set` values win, camera moves add up),
// so a fast drag sends its sum and the final value always goes out.
const queue = [];
let sending = false;
let lastSentMs = -Infinity;

function enqueue(command) {
  const last = queue[queue.length - 1];
  if (command.set && last && last.set) {
    Object.assign(last.set, command.set);
  } else if (command.camera === 'reset') {
    // Moves not yet sent would be undone by the reset anyway.
    while (queue.length && queue[queue.length - 1].camera) queue.pop();
    queue.push(command);
  } else if (command.camera && last && last.camera && last.camera !== 'reset') {
    mergeCamera(last.camera, command.camera);
  } else {
    queue.push(command);
  }
  pump();
}

function mergeCamera(into, move) {
  if (move.orbit_deg) {
    const [a, e] = into.orbit_deg || [0, 0];
    into.orbit_deg = [a + move.orbit_deg[0], e + move.orbit_deg[1]];
  }
  if (move.zoom) into.zoom = (into.zoom || 1) * move.zoom;
  if (move.pan) {
    const [x, y] = into.pan || [0, 0];
    into.pan = [x + move.pan[0], y + move.pan[1]];
  }
}

function pump() {
  showBusy();
  if (sending || queue.length === 0) return;
  const wait = lastSentMs + kCommandPeriodMs - performance.now();
  if (wait > 0) {
    setTimeout(pump, wait);
    return;
  }
  sending = true;
  lastSentMs = performance.now();
  send(queue.shift()).finally(() => {
    sending = false;
    pump();
  });
}

async function send(command) {
  const headers = {'Content-Type': 'application/json'};
  if (token !== null) headers['Authorization'] = `Bearer ${token}`;
  let reply;
  let text;
  try {
    reply = await fetch('/control', {method: 'POST', headers, body: JSON.stringify(command)});
    text = await reply.text();
  } catch (error) {
    return showReply(null, `POST /control: no answer from the daemon (${error.message})`);
  }
  let body = null;
  try {
    body = JSON.parse(text);
  } catch (error) {
    // Not JSON: a daemon without POST /control answers 404/405 in plain text.
  }
  if (body && body.ok === true) return showReply(reply.status, '', body.version);
  const why = body && body.error ? body.error : text.trim() || reply.statusText;
  showReply(reply.status, `POST /control: HTTP ${reply.status}: ${why}`);
}

let answered = 0;
let lastReply = '';
function showReply(status, error, version) {
  ++answered;
  $('control-error').textContent = error;
  lastReply = `command ${answered}: ` +
              (status === null ? 'no answer'
                               : `HTTP ${status}` +
                                     (version !== undefined ? `, settings version ${version}` : ''));
  showBusy();
  if (version !== undefined) seenVersion = Math.max(seenVersion, version);
}

// Whether commands are still on their way: on a slow link the user sees why the image has
// not caught up yet.
function showBusy() {
  const busy = sending || queue.length > 0;
  $('control-reply').textContent = lastReply + (busy ? ' · sending…' : '');
}

// ---- the settings controls --------------------------------------------------------------

const settings = Array.from(document.querySelectorAll('#controls [data-key]'));

function valueOf(input) {
  if (input.type === 'checkbox') return input.checked;
  if (input.type === 'range') return Number(input.value);
  return input.value;
}

function showValue(input) {
  const output = document.querySelector(`output[for="${input.id}"]`);
  if (output) output.textContent = input.value;
}

for (const input of settings) {
  showValue(input);
  // Sliders on `input` (while dragged), checkboxes and selects on `change`; throttling is
  // the queue's.
  const event = input.type === 'range' ? 'input' : 'change';
  input.addEventListener(event, () => {
    showValue(input);
    enqueue({set: {[input.dataset.key]: valueOf(input)}});
  });
}

// The daemon's current settings, from /status "controls" (another viewer, or the
// configuration at start-up). A control the user is working, or whose command has not been
// answered yet, keeps its value: the daemon's would be older. A slider whose key is "auto"
// shows the value the data decided (data-auto names it in /status "view").
let seenVersion = -1;
function applyControls(controls, view) {
  if (controls.version !== undefined && controls.version <= seenVersion) return;
  if (sending || queue.length) return;
  seenVersion = controls.version !== undefined ? controls.version : seenVersion;
  for (const input of settings) {
    let value = controls[input.dataset.key];
    if (value === 'auto' && input.dataset.auto) value = view[input.dataset.auto];
    if (value === undefined || (input === document.activeElement && input.type === 'range')) continue;
    if (input.type === 'checkbox') {
      input.checked = Boolean(value);
    } else if (input.tagName === 'SELECT' &&
               !Array.from(input.options).some((o) => o.value === String(value))) {
      // A file path rather than a preset: show it as an option of its own.
      input.add(new Option(String(value), String(value)));
      input.value = String(value);
    } else {
      input.value = String(value);
    }
    showValue(input);
  }
}

// ---- the camera: drag to orbit, wheel to zoom --------------------------------------------

let drag = null;
frame.addEventListener('pointerdown', (event) => {
  if (event.button !== 0) return;
  drag = {x: event.clientX, y: event.clientY};
  frame.setPointerCapture(event.pointerId);
  frame.classList.add('dragging');
  event.preventDefault();
});
frame.addEventListener('pointermove', (event) => {
  if (!drag) return;
  const dx = event.clientX - drag.x;
  const dy = event.clientY - drag.y;
  if (dx === 0 && dy === 0) return;
  drag = {x: event.clientX, y: event.clientY};
  enqueue({camera: {orbit_deg: [dx * kOrbitDegPerPx, dy * kOrbitDegPerPx]}});
});
function endDrag() {
  drag = null;
  frame.classList.remove('dragging');
}
frame.addEventListener('pointerup', endDrag);
frame.addEventListener('pointercancel', endDrag);
frame.addEventListener('wheel', (event) => {
  event.preventDefault();  // the page does not scroll under the image
  // deltaMode 1 (lines, some mice): about 16 pixels a line.
  const pixels = event.deltaMode === 1 ? event.deltaY * 16 : event.deltaY;
  enqueue({camera: {zoom: Math.exp(-pixels * kZoomPerWheelPx)}});
}, {passive: false});
$('reset-view').addEventListener('click', () => enqueue({camera: 'reset'}));

pollStatus();
