"""ApolloCar3D's conventions in numpy, written from the README's statement of them and independent of the C++
code, for the scripts and the Python tests that recompute what the CLI reports (docs/landmarks.md):

- `split_part(image_id)`: the image split of `shapekit landmarks --split a|b`, SplitMix64(image id) & 1
  (a = 0, b = 1).
- `rotation(roll, pitch, yaw)`: the annotation's Euler angles as Rz(yaw) Ry(pitch) Rx(roll).
- `to_camera(pose, points)`: model points (N, 3), CAD frame in metres, to camera coordinates (N, 3) under
  a 6-vector pose (roll, pitch, yaw, x, y, z): p_cam = R diag(-1, -1, 1) p_model + t, the data README's
  projection convention (the model's x and y are negated first).
"""
import numpy as np

M64 = (1 << 64) - 1


def split_part(image_id):
    x = (image_id + 0x9E3779B97F4A7C15) & M64
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & M64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & M64
    return (x ^ (x >> 31)) & 1


def rotation(roll, pitch, yaw):
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def to_camera(pose, points):
    return (rotation(*pose[:3]) @ (points * [-1, -1, 1]).T).T + pose[3:]
