// The container: a fixed cylindrical wall (axis z, inner radius R), a flat bottom plate moving as
// z_b(t) = A sin(2 pi f (t - t0)) while vibrating (0 otherwise), and a lid: a rigid horizontal plate
// of mass m_lid free to move along z under gravity and the contact forces of the spheres below it.
// Walls use the sphere-sphere contact law with infinite radius and mass (R* = r_i, m* = m_i, as
// LIGGGHTS fix wall/gran); the wall's velocity enters the relative velocity and thus the damping.
// Lab frame: z up, origin at the bottom plate's rest position on the axis.
#pragma once
#include <cmath>

#include "gx/sim/material.hpp"

namespace gx::sim {

struct CylinderWall {
  double radius = 0.015;  // m
};

struct VibratingPlate {
  double amplitude = 0.0;   // A (m)
  double frequency = 50.0;  // f (Hz)
  double t0 = 0.0;          // start of the vibration (s)
  bool active = false;      // false: at rest at z = 0
  double omega() const { return 2.0 * kPi * frequency; }
  double z(double t) const { return active ? amplitude * std::sin(omega() * (t - t0)) : 0.0; }
  double v(double t) const { return active ? amplitude * omega() * std::cos(omega() * (t - t0)) : 0.0; }
};

struct FreeLid {
  bool present = false;
  double mass = 0.0;  // kg
  double z = 0.0;     // height of the plate's lower face (m)
  double v = 0.0;     // m/s
  double f = 0.0;     // force from the last force evaluation, gravity included (N)
};

// Wall indices for the per-particle wall contact history.
enum WallIndex : int { kWallBottom = 0, kWallCylinder = 1, kWallLid = 2, kWallCount = 3 };

struct Walls {
  CylinderWall cylinder;
  VibratingPlate bottom;
  FreeLid lid;
};

}  // namespace gx::sim
