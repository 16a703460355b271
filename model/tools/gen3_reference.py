#!/usr/bin/env python3
"""Independent reference values for the Gen3 dynamics in tandem-model.

Writes model/tests/data/gen3_reference.json: for a few fixed configurations, the tool-point
position, the mass matrix M(q), the gravity torque G(q) and the inverse-dynamics torque
tau(q, qd, qdd).

Independent of the Rust code on purpose: the numbers are typed in again from
/work/shared/robots.md (kortex_description URDF origins and inertials), the kinematics use 4x4
homogeneous matrices, M comes from the kinetic energy (sum of m Jv^T Jv + Jw^T I Jw over the
links' centres of mass), and tau from the Euler-Lagrange equations
    tau = M qdd + Mdot qd - 1/2 d/dq (qd^T M qd) + dV/dq
with the derivatives of M and V taken numerically (4th-order central differences).
The Rust side uses Newton-Euler and the composite-rigid-body algorithm instead.

Usage: python3 model/tools/gen3_reference.py   (needs numpy)
"""
import json
import math
import os

import numpy as np

PI = math.pi
G = 9.81

# joint origin (xyz, rpy) in the parent link frame; every joint turns about its local z.
JOINTS = [
    ((0.0, 0.0, 0.15643), (PI, 0.0, 0.0)),
    ((0.0, 0.005375, -0.12838), (PI / 2, 0.0, 0.0)),
    ((0.0, -0.21038, -0.006375), (-PI / 2, 0.0, 0.0)),
    ((0.0, 0.006375, -0.21038), (PI / 2, 0.0, 0.0)),
    ((0.0, -0.20843, -0.006375), (-PI / 2, 0.0, 0.0)),
    ((0.0, 0.00017505, -0.10593), (PI / 2, 0.0, 0.0)),
    ((0.0, -0.10593, -0.00017505), (-PI / 2, 0.0, 0.0)),
]
END_EFFECTOR = ((0.0, 0.0, -0.061525), (PI, 0.0, 0.0))
TOOL = 0.120

# mass, com, (ixx, iyy, izz, ixy, ixz, iyz) about the com
LINKS = [
    (1.3773, (-2.3e-5, -0.010364, -0.07336), (0.00457, 0.004831, 0.001409, 1e-6, 2e-6, 0.000448)),
    (1.1636, (-4.4e-5, -0.09958, -0.013278), (0.011088, 0.001072, 0.011255, 5e-6, 0.0, -0.000691)),
    (1.1636, (-4.4e-5, -0.006641, -0.117892), (0.010932, 0.011127, 0.001043, 0.0, -7e-6, 0.000606)),
    (0.9302, (-1.8e-5, -0.075478, -0.015006), (0.008147, 0.000631, 0.008316, -1e-6, 0.0, -0.0005)),
    (0.6781, (1e-6, -0.009432, -0.063883), (0.001596, 0.001607, 0.000399, 0.0, 0.0, 0.000256)),
    (0.6781, (1e-6, -0.045483, -0.00965), (0.001641, 0.00041, 0.001641, 0.0, 0.0, -0.000278)),
    (0.364, (-9.3e-5, 0.000132, -0.022905), (0.000214, 0.000223, 0.00024, 0.0, 1e-6, -2e-6)),
]


def rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def homog(xyz, rpy):
    t = np.eye(4)
    t[:3, :3] = rz(rpy[2]) @ ry(rpy[1]) @ rx(rpy[0])
    t[:3, 3] = xyz
    return t


def link_transforms(q):
    """World (base) transforms of the seven link frames and of the tool frame."""
    t = np.eye(4)
    out = []
    for (xyz, rpy), qi in zip(JOINTS, q):
        rot = np.eye(4)
        rot[:3, :3] = rz(qi)
        t = t @ homog(xyz, rpy) @ rot
        out.append(t.copy())
    tool = t @ homog(*END_EFFECTOR) @ homog((0.0, 0.0, TOOL), (0.0, 0.0, 0.0))
    return out, tool


def inertia(i):
    ixx, iyy, izz, ixy, ixz, iyz = i
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def mass_matrix(q):
    ts, _ = link_transforms(q)
    n = len(q)
    m_out = np.zeros((n, n))
    for i, (m, com, iner) in enumerate(LINKS):
        ti = ts[i]
        c = ti[:3, :3] @ np.array(com) + ti[:3, 3]
        jv = np.zeros((3, n))
        jw = np.zeros((3, n))
        for j in range(i + 1):
            z = ts[j][:3, 2]
            o = ts[j][:3, 3]
            jv[:, j] = np.cross(z, c - o)
            jw[:, j] = z
        iw = ti[:3, :3] @ inertia(iner) @ ti[:3, :3].T
        m_out += m * jv.T @ jv + jw.T @ iw @ jw
    return m_out


def potential(q):
    ts, _ = link_transforms(q)
    v = 0.0
    for i, (m, com, _) in enumerate(LINKS):
        c = ts[i][:3, :3] @ np.array(com) + ts[i][:3, 3]
        v += m * G * c[2]
    return v


def d4(f, x, d, h=1e-4):
    """4th-order central difference of f along direction d."""
    return (-f(x + 2 * h * d) + 8 * f(x + h * d) - 8 * f(x - h * d) + f(x - 2 * h * d)) / (12 * h)


def gravity(q):
    n = len(q)
    return np.array([d4(potential, q, np.eye(n)[k]) for k in range(n)])


def inverse_dynamics(q, qd, qdd):
    n = len(q)
    m = mass_matrix(q)
    mdot = d4(mass_matrix, q, qd)
    dke = np.array([qd @ d4(mass_matrix, q, np.eye(n)[k]) @ qd for k in range(n)])
    return m @ qdd + mdot @ qd - 0.5 * dke + gravity(q)


def main():
    rng = np.random.default_rng(20261213)
    cases = []
    configs = [np.zeros(7), np.array([0.0, PI / 6, 0.0, PI / 2, 0.0, -PI / 6, 0.0])]
    configs += [rng.uniform(-2.5, 2.5, 7) for _ in range(4)]
    for q in configs:
        qd = rng.uniform(-1.2, 1.2, 7)
        qdd = rng.uniform(-3.0, 3.0, 7)
        _, tool = link_transforms(q)
        cases.append({
            "q": q.tolist(),
            "qd": qd.tolist(),
            "qdd": qdd.tolist(),
            "tool_position": tool[:3, 3].tolist(),
            "mass_matrix": mass_matrix(q).tolist(),
            "gravity": gravity(q).tolist(),
            "tau": inverse_dynamics(q, qd, qdd).tolist(),
        })
    here = os.path.dirname(os.path.abspath(__file__))
    path = os.path.join(here, "..", "tests", "data", "gen3_reference.json")
    with open(path, "w") as f:
        json.dump({
            "generator": "model/tools/gen3_reference.py (numpy, Euler-Lagrange with numerical derivatives)",
            "gravity": [0.0, 0.0, -G],
            "cases": cases,
        }, f, indent=1)
        f.write("\n")
    print(f"wrote {len(cases)} cases to {os.path.normpath(path)}")


if __name__ == "__main__":
    main()
