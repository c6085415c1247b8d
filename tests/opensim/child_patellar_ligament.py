#!/usr/bin/env python3
"""The child MRI model's patellar ligament insertion, as KneeLoad's database converter takes it.

The default database's quadriceps insert at gait2392's RTT, the tibia mesh's most anterior
vertex in its proximal third: 74 mm below KJC, where the tuberosity's prominence is, not where
the patellar ligament attaches (its proximal part, a patellar ligament's length below the
patella). With `settings.patella = "tendon"` the ligament inserts instead at the point the MRI-based
child model of Falisse et al. (2020, subject1_MRI.osim in ../shared/data/child-mri-model) gives
its `pat_lig_r`, carried onto gait2392 by crate/convert/src/patella.rs. This prints what the
converter's constants are, at knee flexion 0, in the child's tibia_r axes (x anterior, y
proximal, z lateral; the knee flexes about tibia_r's z), from the child's KJC (the midpoint of
its RLE and RME):

- the ligament's tibial point, mm;
- the child's shank length, KJC to AJC (the midpoint of RLM and RMM), mm;
- for reference, the ligament's patellar point and its length at the model's default pose.

Needs OpenSim 4.6 (`pip install opensim`) and ../shared/data/child-mri-model beside the clone:

    python3 tests/opensim/child_patellar_ligament.py
"""
import math
import os

import opensim as osim

HERE = os.path.dirname(os.path.abspath(__file__))
MODEL = os.path.join(HERE, "..", "..", "..", "shared", "data", "child-mri-model", "subject1_MRI.osim")


def main():
    model = osim.Model(MODEL)
    state = model.initSystem()
    model.getCoordinateSet().get("knee_flex_r").setValue(state, 0.0)
    model.realizePosition(state)
    bodies = model.getBodySet()
    femur, tibia, patella = bodies.get("femur_r"), bodies.get("tibia_r"), bodies.get("patella_r")
    markers = model.getMarkerSet()

    def marker(name):
        loc = markers.get(name).get_location()
        return [loc.get(k) for k in range(3)]

    def in_tibia(body, p):
        v = body.findStationLocationInAnotherFrame(state, osim.Vec3(*p), tibia)
        return [v.get(k) for k in range(3)]

    le, me = in_tibia(femur, marker("RLE")), in_tibia(femur, marker("RME"))
    kjc = [(a + b) / 2 for a, b in zip(le, me)]
    ajc = [(a + b) / 2 for a, b in zip(marker("RLM"), marker("RMM"))]
    path = osim.Muscle.safeDownCast(model.getForceSet().get("pat_lig_r")).getGeometryPath().getPathPointSet()
    tibial = patellar = None
    for i in range(path.getSize()):
        point = path.get(i)
        loc = point.getLocation(state)
        loc = [loc.get(k) for k in range(3)]
        if point.getParentFrame().getName() == "tibia_r":
            tibial = loc
        else:
            patellar = in_tibia(patella, loc)
    rel = [(a - b) * 1e3 for a, b in zip(tibial, kjc)]
    print("ligament tibial point from KJC (mm): %.4f %.4f %.4f" % tuple(rel))
    print("shank length KJC-AJC (mm): %.4f" % (math.dist(kjc, ajc) * 1e3))
    print("ligament patellar point from KJC at the default pose (mm): %.1f %.1f %.1f" % tuple((a - b) * 1e3 for a, b in zip(patellar, kjc)))
    print("ligament length at the default pose (mm): %.1f" % (math.dist(tibial, patellar) * 1e3))


if __name__ == "__main__":
    main()
