#!/usr/bin/env python3
"""gait2392's rolling knee, as KneeLoad's shank frame sees it: the facts behind issue 11's notes.

KneeLoad's knee is a hinge at the epicondylar midpoint (KJC, a femoral point that is also the
shank frame's origin). gait2392's tibia translates with flexion (the planar knee of Yamaguchi &
Zajac 1989). For knee flexion 0-120 deg this prints, in gait2392's tibia frame (x anterior,
y proximal, mm):

- roll: how far the tibia has moved relative to KJC since full extension (minus KJC's
  displacement in the tibia frame): the offset a tibial point would need in KneeLoad's shank frame;
- icr: the tibia's instantaneous centre of rotation relative to KJC (zero velocity point of
  the tibia relative to the femur, from the knee_r translation splines);
- gait2392's patella point (the mean of the quadriceps' moving points), the patellar tendon angle
  of the line from the tibial tuberosity (RTT, the default database's landmark) to it, and that
  line's moment arm about the ICR and about KJC.

It also writes tests/data/opensim_gait2392_knee_kinematics.csv (roll and icr every 5 deg from
-10 to 120 deg, mm), the reference tests/knee.rs compares the database's `knee_kinematics` with.

Needs OpenSim 4.6 (`pip install opensim`) and ../shared/data/gait2392 beside the clone:

    python3 tests/opensim/gait2392_knee_kinematics.py
"""
import math
import os

import opensim as osim

HERE = os.path.dirname(os.path.abspath(__file__))
MODEL = os.path.join(HERE, "..", "..", "..", "shared", "data", "gait2392", "gait2392_thelen2003muscle.osim")
# The default database's landmarks (crate/data/gait2392-kneeload.json): RTT in tibia_r, and KJC
# (the midpoint of RLE and RME) in femur_r, m.
RTT = (0.039, -0.082205)
KJC_FEMUR = ((-0.002143 + 0.00683) / 2, (-0.406302 - 0.402541) / 2)
QUADRICEPS = ["rect_fem_r", "vas_med_r", "vas_int_r", "vas_lat_r"]


def main():
    model = osim.Model(MODEL)
    state = model.initSystem()
    knee = model.getCoordinateSet().get("knee_angle_r")
    femur, tibia = model.getBodySet().get("femur_r"), model.getBodySet().get("tibia_r")

    def pose(flexion_deg):
        knee.setValue(state, -math.radians(flexion_deg))
        model.realizePosition(state)

    def in_frame(point, source, target):
        p = source.findStationLocationInAnotherFrame(state, osim.Vec3(point[0], point[1], 0.0), target)
        return (p.get(0), p.get(1))

    def tibia_origin(flexion_deg):
        pose(flexion_deg)
        return in_frame((0.0, 0.0), tibia, femur)

    def roll_and_icr(flexion):
        h = 1e-4
        a, b = tibia_origin(flexion - h), tibia_origin(flexion + h)
        # d(origin)/d(flexion in rad); the tibia turns by -1 rad per rad of flexion about +z, so
        # the zero-velocity point is origin - z x d(origin).
        d = ((b[0] - a[0]) / (2 * math.radians(h)), (b[1] - a[1]) / (2 * math.radians(h)))
        o = tibia_origin(flexion)
        icr_femur = (o[0] + d[1], o[1] - d[0])
        pose(flexion)
        return in_frame(icr_femur, femur, tibia), in_frame(KJC_FEMUR, femur, tibia)

    _, kjc_zero = roll_and_icr(0)
    with open(os.path.join(HERE, "..", "data", "opensim_gait2392_knee_kinematics.csv"), "w") as out:
        out.write("# gait2392 knee_r (OpenSim 4.6), written by tests/opensim/gait2392_knee_kinematics.py: tibia_r axes, mm, from KJC\n")
        out.write("knee_flexion_deg,roll_x_mm,roll_y_mm,icr_x_mm,icr_y_mm\n")
        for flexion in range(-10, 121, 5):
            icr, kjc = roll_and_icr(flexion)
            out.write(
                f"{flexion},{-(kjc[0] - kjc_zero[0]) * 1e3:.4f},{-(kjc[1] - kjc_zero[1]) * 1e3:.4f},"
                f"{(icr[0] - kjc[0]) * 1e3:.4f},{(icr[1] - kjc[1]) * 1e3:.4f}\n"
            )

    print("flexion  roll_x  roll_y   icr_x   icr_y  patella_x patella_y  angle  arm_icr  arm_kjc   (mm, deg)")
    for flexion in range(0, 121, 10):
        icr, kjc = roll_and_icr(flexion)
        points = []
        for name in QUADRICEPS:
            path = model.getMuscles().get(name).getGeometryPath().getCurrentPath(state)
            for i in range(path.getSize()):
                if path.get(i).getBodyName() == "tibia_r":
                    loc = path.get(i).getLocation(state)
                    points.append((loc.get(0), loc.get(1)))
                    break
        px = sum(p[0] for p in points) / len(points)
        py = sum(p[1] for p in points) / len(points)
        ux, uy = px - RTT[0], py - RTT[1]
        norm = math.hypot(ux, uy)
        ux, uy = ux / norm, uy / norm

        def arm(c):
            return abs((RTT[0] - c[0]) * uy - (RTT[1] - c[1]) * ux)

        print(
            f"{flexion:7d} {-(kjc[0] - kjc_zero[0]) * 1e3:7.1f} {-(kjc[1] - kjc_zero[1]) * 1e3:7.1f} {(icr[0] - kjc[0]) * 1e3:7.1f} "
            f"{(icr[1] - kjc[1]) * 1e3:7.1f} {px * 1e3:10.1f} {py * 1e3:9.1f} {math.degrees(math.atan2(ux, uy)):6.1f} "
            f"{arm(icr) * 1e3:8.1f} {arm(kjc) * 1e3:8.1f}"
        )


if __name__ == "__main__":
    main()
