// The percas memory browser: plain JavaScript over the read-only JSON API.
'use strict';

const view = document.getElementById('view');

function el(tag, attrs, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === 'class') node.className = v; else node.setAttribute(k, v);
  }
  for (const c of children.flat()) {
    if (c === null || c === undefined) continue;
    node.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return node;
}

async function api(path, options) {
  const response = await fetch(path, options);
  const body = await response.json();
  if (!response.ok) throw new Error(body.error || response.statusText);
  return body;
}

function time(ns) { return ns ? new Date(ns / 1e6).toISOString().replace('T', ' ').replace('Z', '') : ''; }
function link(hash, text) { return el('a', { href: hash }, text); }
function fixed(v, d = 3) { return typeof v === 'number' ? v.toFixed(d) : ''; }
function attributeText(o) {
  const keys = Object.keys(o).filter(k => !['identity', 'state', 'pose', 'first_seen_ns', 'last_seen_ns', 'first_seen',
    'last_seen', 'provenance', 'matched', 'score'].includes(k));
  return keys.map(k => k + ': ' + (Array.isArray(o[k]) ? o[k].join(', ') : (typeof o[k] === 'object' ? JSON.stringify(o[k]) : o[k]))).join('; ');
}

function objectsTable(objects, id) {
  return el('table', { id },
    el('thead', {}, el('tr', {}, ['identity', 'state', 'first seen', 'last seen', 'position', 'attributes'].map(h => el('th', {}, h)))),
    el('tbody', {}, objects.map(o => el('tr', { 'data-object': o.identity },
      el('td', {}, link('#/object/' + encodeURIComponent(o.identity), o.identity)),
      el('td', { class: 'state-' + o.state }, o.state),
      el('td', {}, time(o.first_seen_ns)), el('td', {}, time(o.last_seen_ns)),
      el('td', {}, o.pose && o.pose.position ? o.pose.position.map(v => fixed(v)).join(', ') + ' (' + (o.pose.frame || '?') + ')' : ''),
      el('td', {}, attributeText(o))))));
}

async function showScenes() {
  const data = await api('/api/scenes?order=desc&limit=200');
  view.replaceChildren(el('h2', {}, 'Scenes, newest first'),
    data.scenes.length ? el('div', { class: 'grid', id: 'scenes' }, data.scenes.map(s => el('a', { href: '#/scene/' + s.id, class: 'card', 'data-scene': s.id },
      el('img', { src: '/api/scenes/' + s.id + '/image.png?overlay=1&labels=0&width=160', alt: s.frame_id, loading: 'lazy', width: '160', height: '120' }),
      el('div', {}, time(s.time_ns)), el('div', { class: 'muted' }, s.frame_id + ' · ' + s.hypotheses + ' objects'))))
      : el('p', { class: 'muted' }, 'no scenes stored'));
}

// A hypothesis' annotations, folded: type, producer, confidence, features.
function annotationsDetails(annotations) {
  const entries = Object.entries(annotations || {});
  return el('details', {}, el('summary', {}, entries.length + ' types'),
    entries.map(([type, list]) => el('div', { class: 'annotation' }, el('b', {}, type), ' ',
      list.map(a => a.annotator + ' (' + fixed(a.confidence, 2) + '): ' + JSON.stringify(a.features)).join('; '))));
}

async function showScene(id) {
  const s = await api('/api/scenes/' + encodeURIComponent(id));
  const f = s.frame;
  const timings = Object.entries(f.timing_ms || {});
  view.replaceChildren(el('h2', {}, 'Scene ' + id),
    el('p', { class: 'muted' }, time(f.stamp_ns) + ' · ' + f.source + ' · pipeline ' + s.pipeline + ' · percas ' + s.percas_version),
    el('img', { class: 'scene', src: '/api/scenes/' + id + '/image.png?overlay=1', alt: 'scene ' + id }),
    el('h3', {}, 'Hypotheses'),
    el('table', { id: 'hypotheses' },
      el('thead', {}, el('tr', {}, ['id', 'identity', 'points', 'colour', 'shape', 'size', 'location', 'model', 'annotations'].map(h => el('th', {}, h)))),
      el('tbody', {}, f.objects.map(o => el('tr', {},
        el('td', {}, o.id),
        el('td', {}, o.identity ? link('#/object/' + encodeURIComponent(o.identity), o.identity) : ''),
        el('td', { class: 'n' }, o.points), el('td', {}, (o.color || []).join(', ')), el('td', {}, o.shape || ''),
        el('td', {}, o.size || ''), el('td', {}, o.location || ''),
        el('td', {}, o.recognition ? o.recognition.model + ' ' + fixed(o.recognition.score, 2) : ''),
        el('td', {}, annotationsDetails(o.annotations)))))),
    el('h3', {}, 'Timings (ms)'),
    el('table', { id: 'timings' }, el('tbody', {}, timings.map(([k, v]) => el('tr', {}, el('td', {}, k), el('td', { class: 'n' }, fixed(v, 2)))))),
    f.warnings ? el('p', { class: 'error' }, f.warnings.map(w => w.step + ': ' + w.message).join('; ')) : null);
}

async function showObjects() {
  const params = new URLSearchParams(location.hash.split('?')[1] || '');
  const state = params.get('state') || 'any', offset = Number(params.get('offset') || 0), page = 200;
  const data = await api('/api/objects?state=' + encodeURIComponent(state) + '&limit=' + page + '&offset=' + offset);
  const select = el('select', { id: 'state' }, ['any', 'present', 'occluded', 'gone'].map(s => {
    const option = el('option', { value: s }, s);
    if (s === state) option.selected = true;
    return option;
  }));
  select.addEventListener('change', () => { location.hash = '#/objects?state=' + select.value; });
  const pager = el('span', { id: 'pager' },
    offset > 0 ? link('#/objects?state=' + state + '&offset=' + Math.max(0, offset - page), '« newer') : null, ' ',
    data.more ? link('#/objects?state=' + state + '&offset=' + (offset + page), 'older »') : null);
  view.replaceChildren(el('h2', {}, 'Remembered objects, most recently seen first'),
    el('p', {}, 'state ', select, ' · objects ' + (data.objects.length ? (offset + 1) + '–' + (offset + data.objects.length) : 'none') + ' ', pager),
    objectsTable(data.objects, 'objects'));
}

function positionsPlot(sightings) {
  const points = sightings.map(s => s.world_position || s.sensor_position).filter(Boolean);
  if (points.length < 1) return null;
  const xs = points.map(p => p[0]), ys = points.map(p => p[1]);
  // At least half a metre across, so that centimetres of noise look like centimetres.
  const span = Math.max(0.5, Math.max(...xs) - Math.min(...xs) + 0.1, Math.max(...ys) - Math.min(...ys) + 0.1);
  const x0 = (Math.min(...xs) + Math.max(...xs) - span) / 2, y0 = (Math.min(...ys) + Math.max(...ys) - span) / 2;
  const scale = 300 / span;
  const ns = 'http://www.w3.org/2000/svg';
  const svg = document.createElementNS(ns, 'svg');
  svg.setAttribute('width', '320'); svg.setAttribute('height', '320'); svg.setAttribute('id', 'positions');
  points.forEach((p, i) => {
    const c = document.createElementNS(ns, 'circle');
    c.setAttribute('cx', String(10 + (p[0] - x0) * scale)); c.setAttribute('cy', String(310 - (p[1] - y0) * scale));
    c.setAttribute('r', i === 0 ? '5' : '3'); c.setAttribute('fill', i === 0 ? '#c22' : '#4a7fc1');
    svg.append(c);
  });
  return el('div', {}, el('h3', {}, 'Positions seen from above (x, y over ' + span.toFixed(2) + ' m; newest red)'), svg);
}

async function showObject(id) {
  const data = await api('/api/objects/' + encodeURIComponent(id));
  const o = data.object;
  const provenance = Object.entries(o.provenance || {});
  view.replaceChildren(el('h2', {}, 'Object ' + id),
    objectsTable([o], 'object'),
    el('h3', {}, 'Where each attribute came from'),
    el('table', { id: 'provenance' },
      el('thead', {}, el('tr', {}, ['attribute', 'value', 'annotator', 'confidence', 'frame', 'age'].map(h => el('th', {}, h)))),
      el('tbody', {}, provenance.flatMap(([k, list]) => (Array.isArray(list) ? list : [list]).map(p => el('tr', {},
        el('td', {}, k), el('td', {}, typeof p.value === 'number' ? fixed(p.value) : String(p.value)), el('td', {}, p.annotator || ''),
        el('td', { class: 'n' }, fixed(p.confidence, 2)), el('td', {}, p.frame_id || ''),
        el('td', { class: 'n' }, p.age_s !== undefined ? Math.round(p.age_s) + ' s' : '')))))),
    positionsPlot(data.sightings),
    el('h3', {}, 'Sightings, newest first (' + data.sightings.length + ' in the last ' + data.scenes_looked_at + ' of ' + data.scenes_in_span + ' scenes of its time span)'),
    el('div', { class: 'grid', id: 'sightings' }, data.sightings.map(s => el('a', { href: '#/scene/' + s.scene, class: 'card' },
      el('img', { src: '/api/scenes/' + s.scene + '/image.png?overlay=1&labels=0&width=160&crop=' + encodeURIComponent(s.hypothesis), alt: s.frame_id }),
      el('div', {}, time(s.time_ns)), el('div', { class: 'muted' }, s.frame_id)))));
}

async function route() {
  const hash = location.hash || '#/scenes';
  const [path] = hash.slice(1).split('?');
  const parts = path.split('/').filter(Boolean);
  try {
    if (parts[0] === 'scene' && parts[1]) await showScene(decodeURIComponent(parts[1]));
    else if (parts[0] === 'objects') await showObjects();
    else if (parts[0] === 'object' && parts[1]) await showObject(decodeURIComponent(parts[1]));
    else await showScenes();
  } catch (e) {
    view.replaceChildren(el('p', { class: 'error', id: 'error' }, e.message));
  }
}

document.getElementById('query-form').addEventListener('submit', async event => {
  event.preventDefault();
  const out = document.getElementById('query-result');
  try {
    const answer = await api('/api/query', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: document.getElementById('query').value });
    out.replaceChildren(el('p', {}, answer.objects.length + ' objects (' + answer.examined + ' examined)'), objectsTable(answer.objects, 'answer'));
  } catch (e) {
    out.replaceChildren(el('p', { class: 'error' }, e.message));
  }
});

api('/api/memory').then(m => {
  document.getElementById('memory').textContent = m.uri + ' · ' + m.scenes + ' scenes · ' + m.objects + ' objects';
}).catch(() => {});
window.addEventListener('hashchange', route);
route();
