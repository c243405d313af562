// Body meshes from /api/mesh: little-endian Float32 x y z per vertex, then Uint32 triangle
// indices, with the counts taken from the scene message (the file itself has no header).
export function parseMesh(buffer, vertexCount, triangleCount) {
  const vc = Number(vertexCount);
  const tc = Number(triangleCount);
  if (!Number.isInteger(vc) || !Number.isInteger(tc) || vc < 0 || tc < 0)
    throw new Error(`bad counts ${vertexCount}/${triangleCount}`);
  const need = 12 * vc + 12 * tc;
  if (buffer.byteLength !== need)
    throw new Error(`mesh is ${buffer.byteLength} bytes, expected ${need}`);
  const view = new DataView(buffer);
  // DataView rather than typed-array views: the wire is little-endian whatever the host is.
  const positions = new Float32Array(3 * vc);
  for (let i = 0; i < positions.length; i++) positions[i] = view.getFloat32(4 * i, true);
  const indices = new Uint32Array(3 * tc);
  const base = 12 * vc;
  for (let i = 0; i < indices.length; i++) {
    const k = view.getUint32(base + 4 * i, true);
    if (k >= vc) throw new Error(`triangle index ${k} out of ${vc} vertices`);
    indices[i] = k;
  }
  for (let i = 0; i < positions.length; i++)
    if (!Number.isFinite(positions[i])) throw new Error('non-finite vertex');
  return { positions, indices };
}

export async function fetchMesh(url, vertexCount, triangleCount, signal) {
  const res = await fetch(url, { signal });
  if (!res.ok) throw new Error(`${url}: HTTP ${res.status}`);
  return parseMesh(await res.arrayBuffer(), vertexCount, triangleCount);
}
