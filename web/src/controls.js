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

  /// Frames a bounding sphere, looking along the box's thinnest axis (the largest silhouette),
  /// slightly from above; +y is up unless y is the thinnest axis (then +z is).
  frame(center, radius, size = new THREE.Vector3(1, 1, 0)) {
    this.target.copy(center);
    this.radius = radius;
    const fov = THREE.MathUtils.degToRad(this.camera.fov);
    const s = [size.x, size.y, size.z];
    const thin = s.indexOf(Math.min(...s));
    // Fit the box's two visible extents into the view, then step back by half its depth.
    const upAxis = thin === 1 ? 2 : 1, across = 3 - thin - upAxis;
    const t = Math.tan(fov / 2);
    const dist = Math.max(s[upAxis] / 2 / t, s[across] / 2 / (t * (this.camera.aspect || 1))) * 1.12 + s[thin] / 2;
    const view = new THREE.Vector3().setComponent(thin, 1);
    const up = thin === 1 ? new THREE.Vector3(0, 0, 1) : new THREE.Vector3(0, 1, 0);
    const dir = view.addScaledVector(up, 0.25).normalize();
    this.camera.position.copy(center).addScaledVector(dir, dist);
    this.camera.near = dist / 100;
    this.camera.far = dist * 100;
    this.camera.up.copy(up);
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
