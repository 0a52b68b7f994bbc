// Builds the mesh's bounds tree off the page's thread, reporting progress (see scene.js).
import { BufferAttribute, BufferGeometry } from 'three';
import { MeshBVH } from 'three-mesh-bvh';

self.onmessage = ({ data }) => {
  try {
    const geom = new BufferGeometry();
    geom.setAttribute('position', new BufferAttribute(data.position, 3));
    geom.setIndex(new BufferAttribute(data.index, 1));
    let last = 0;
    const bvh = new MeshBVH(geom, {
      indirect: true,
      onProgress: (p) => {
        const now = performance.now();
        if (now - last > 30) { last = now; self.postMessage({ progress: Math.min(p, 1) }); }
      },
    });
    const serialized = MeshBVH.serialize(bvh, { cloneBuffers: false });
    serialized.index = null;  // the page keeps its own index (never reordered: indirect)
    self.postMessage({ serialized }, serialized.roots.concat(serialized.indirectBuffer ? [serialized.indirectBuffer.buffer] : []));
  } catch (e) {
    self.postMessage({ error: String(e) });
  }
};
