// The server's API (see server/http_server.h). Every call throws an Error carrying the
// server's {"error": "..."} message on a non-2xx answer.

async function check(res) {
  if (res.ok) return res;
  let message = `${res.status} ${res.statusText}`;
  try {
    const j = await res.json();
    if (j && j.error) message = j.error;
  } catch (_) { /* not JSON */ }
  const err = new Error(message);
  err.status = res.status;
  throw err;
}

/// fetch() that marks a network failure (the server is not running) as err.unreachable.
async function request(path, init) {
  try {
    return await fetch(path, init);
  } catch (e) {
    const err = new Error(`server unreachable (${path})`);
    err.unreachable = true;
    throw err;
  }
}

export async function getJSON(path) {
  return (await check(await request(path, { cache: 'no-store' }))).json();
}

export async function sendJSON(method, path, body) {
  const res = await request(path, {
    method,
    headers: { 'Content-Type': 'application/json' },
    body: body === undefined ? undefined : (typeof body === 'string' ? body : JSON.stringify(body)),
  });
  return (await check(res)).json();
}

export async function post(path) {
  return (await check(await request(path, { method: 'POST', headers: { 'Content-Type': 'application/json' } }))).json();
}

/// GET a binary answer; `onProgress(received, total)` follows the download when given.
export async function getBinary(path, onProgress = null) {
  const res = await check(await request(path, { cache: 'no-store' }));
  const version = Number(res.headers.get('X-Polychrome-Version') || 0);
  const total = Number(res.headers.get('Content-Length') || 0);
  if (!onProgress || !res.body || !total) return { buffer: await res.arrayBuffer(), version };
  const out = new Uint8Array(total);
  const reader = res.body.getReader();
  let received = 0;
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    if (received + value.length > total) throw new Error(`${path}: more bytes than announced`);
    out.set(value, received);
    received += value.length;
    onProgress(received, total);
  }
  if (received !== total) throw new Error(`${path}: ${received} of ${total} bytes received`);
  return { buffer: out.buffer, version };
}

/// Decodes GET /api/geometry: header u32 × 6 {'GEOM', 1, V, T, F, 0}, f32 positions[3V],
/// u32 triangles[3T], u32 triangle_face[T] (little-endian).
export function decodeGeometry(buffer) {
  const h = new Uint32Array(buffer, 0, 6);
  if (h[0] !== 0x4d4f4547 || h[1] !== 1) throw new Error('geometry: unknown format');
  const [V, T, F] = [h[2], h[3], h[4]];
  let off = 24;
  const positions = new Float32Array(buffer, off, 3 * V);
  off += 12 * V;
  const triangles = new Uint32Array(buffer, off, 3 * T);
  off += 12 * T;
  const triangleFace = new Uint32Array(buffer, off, T);
  return { V, T, F, positions, triangles, triangleFace };
}
