// Camera navigation that leaves the left button to painting: right-drag orbits around the
// target, middle-drag or shift+drag (any button) pans, the wheel zooms toward the target.
import * as THREE from 'three';

export class ViewControls {
  constructor(camera, element, onChange) {
    this.camera = camera;
    this.element = element;
    this.onChange = onChange;
    this.target = new THREE.Vector3();
    this.radius = 1;         // the model's bounding radius (sets zoom limits and pan speed)
    this.drag = null;        // {mode: 'orbit'|'pan', x, y}
    element.addEventListener('contextmenu', (e) => e.preventDefault());
    element.addEventListener('wheel', (e) => this.wheel(e), { passive: false });
  }

  /// Frames a box seen from direction `dir` (toward the camera) with the camera's `up`: the
  /// extent across the view of `positions` (flat xyz; the box's corners when absent) fits, and
  /// the camera steps back by half the depth.
  frameBox(box, dir, up, positions = null) {
    const center = box.getCenter(new THREE.Vector3());
    this.target.copy(center);
    this.radius = box.min.distanceTo(box.max) / 2 || 1;
    const back = dir.clone().normalize();
    const right = new THREE.Vector3().crossVectors(up, back).normalize();
    const trueUp = new THREE.Vector3().crossVectors(back, right).normalize();
    let w = 0, h = 0, d = 0;
    const c = new THREE.Vector3();
    const extend = () => {
      c.sub(center);
      w = Math.max(w, Math.abs(c.dot(right)));
      h = Math.max(h, Math.abs(c.dot(trueUp)));
      d = Math.max(d, Math.abs(c.dot(back)));
    };
    if (positions) for (let i = 0; i < positions.length; i += 3) { c.set(positions[i], positions[i + 1], positions[i + 2]); extend(); }
    else for (let i = 0; i < 8; ++i) { c.set(i & 1 ? box.max.x : box.min.x, i & 2 ? box.max.y : box.min.y, i & 4 ? box.max.z : box.min.z); extend(); }
    const t = Math.tan(THREE.MathUtils.degToRad(this.camera.fov) / 2);
    const dist = Math.max(h / t, w / (t * (this.camera.aspect || 1))) * 1.08 + d;
    this.camera.position.copy(center).addScaledVector(back, dist);
    this.camera.near = dist / 100;
    this.camera.far = dist * 100;
    this.camera.up.copy(trueUp);
    this.camera.lookAt(this.target);
    this.camera.updateProjectionMatrix();
    this.onChange();
  }

  /// Whether this pointerdown starts a navigation drag (then it is consumed).
  begin(e) {
    let mode = null;
    if (e.shiftKey || e.button === 1) mode = 'pan';
    else if (e.button === 2) mode = 'orbit';
    if (!mode) return false;
    this.drag = { mode, x: e.clientX, y: e.clientY };
    return true;
  }

  move(e) {
    if (!this.drag) return false;
    const dx = e.clientX - this.drag.x, dy = e.clientY - this.drag.y;
    this.drag.x = e.clientX;
    this.drag.y = e.clientY;
    if (this.drag.mode === 'orbit') this.orbit(dx, dy);
    else this.pan(dx, dy);
    this.onChange();
    return true;
  }

  end() {
    const was = !!this.drag;
    this.drag = null;
    return was;
  }

  orbit(dx, dy) {
    const h = this.element.clientHeight || 1;
    const angle = (2 * Math.PI) / h;
    const offset = this.camera.position.clone().sub(this.target);
    const up = this.camera.up.clone();
    // Yaw around the camera's up, pitch around its right: a free trackball that never flips.
    const right = new THREE.Vector3().crossVectors(up, offset).normalize();
    const qYaw = new THREE.Quaternion().setFromAxisAngle(up, -dx * angle);
    const qPitch = new THREE.Quaternion().setFromAxisAngle(right, -dy * angle);
    const q = qYaw.multiply(qPitch);
    offset.applyQuaternion(q);
    this.camera.up.applyQuaternion(q);
    this.camera.position.copy(this.target).add(offset);
    this.camera.lookAt(this.target);
  }

  pan(dx, dy) {
    const dist = this.camera.position.distanceTo(this.target);
    const h = this.element.clientHeight || 1;
    const perPixel = (2 * dist * Math.tan(THREE.MathUtils.degToRad(this.camera.fov) / 2)) / h;
    const m = this.camera.matrix;
    const right = new THREE.Vector3().setFromMatrixColumn(m, 0);
    const up = new THREE.Vector3().setFromMatrixColumn(m, 1);
    const shift = right.multiplyScalar(-dx * perPixel).add(up.multiplyScalar(dy * perPixel));
    this.camera.position.add(shift);
    this.target.add(shift);
  }

  wheel(e) {
    e.preventDefault();
    const factor = Math.exp(Math.sign(e.deltaY) * Math.min(Math.abs(e.deltaY), 200) * 0.0015);
    const offset = this.camera.position.clone().sub(this.target);
    const len = THREE.MathUtils.clamp(offset.length() * factor, this.radius * 0.02, this.radius * 50);
    offset.setLength(len);
    this.camera.position.copy(this.target).add(offset);
    this.onChange();
  }
}
