#!/usr/bin/env python3
"""Hip, knee and ankle moment arms of OpenSim's scaled subject01 model in its static trial.

Writes tests/data/opensim_subject01_moment_arms.csv and tests/data/opensim_subject01_axes.csv,
the references that tests/moment_arms.rs
checks KneeLoad's scaled model against (the method's "one hip centre" check: in the reference
posture the hip muscles' moment arms of a scaled subject stay within 15 % of OpenSim's scaled
model of that subject).

Needs OpenSim 4.6 (`pip install opensim`) and ../shared/data/subject01-walk beside the clone:

    python3 tests/opensim/subject01_moment_arms.py

1. Inverse kinematics of subject01_static.trc (1.0-2.0 s, the window OpenSim's scale setup
   uses) with subject01_simbody.osim, every model marker the trial has at weight 1; the
   coordinates are averaged over the window: the static posture.
2. In that posture, each muscle's moment arm (OpenSim's computeMomentArm, -dL/dq, m) about
   hip_flexion, hip_adduction, hip_rotation, knee_angle and ankle_angle of its side.
3. Each of those coordinates' axis in the ground frame (the child body's angular velocity per
   unit coordinate speed, by a finite difference of its orientation), a unit vector: the
   second file. The ground frame is the trial's lab frame (X forward, Y up, Z right), which is
   KneeLoad's canonical frame for this trial.

Sign conventions are OpenSim gait2392's: hip flexion, adduction and internal rotation
positive on both sides; knee_angle positive in EXTENSION (gait2392's knee angle is negative in
flexion); ankle_angle positive in dorsiflexion.
"""
import csv
import os
import sys
import tempfile

import opensim as osim

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
DATA = os.path.join(ROOT, "..", "shared", "data", "subject01-walk")
OUT = os.path.join(ROOT, "tests", "data", "opensim_subject01_moment_arms.csv")
OUT_AXES = os.path.join(ROOT, "tests", "data", "opensim_subject01_axes.csv")
COORDS = ["hip_flexion", "hip_adduction", "hip_rotation", "knee_angle", "ankle_angle"]
WINDOW = (1.0, 2.0)


def static_posture(model, trc):
    """Mean IK coordinates (rad or m) over WINDOW."""
    markers = osim.MarkerData(trc)
    arr = markers.getMarkerNames()
    names = {arr.get(i) for i in range(arr.getSize())}
    tasks = osim.IKTaskSet()
    ms = model.getMarkerSet()
    for i in range(ms.getSize()):
        name = ms.get(i).getName()
        if name in names:
            t = osim.IKMarkerTask()
            t.setName(name)
            t.setWeight(1.0)
            tasks.cloneAndAppend(t)
    out = os.path.join(tempfile.mkdtemp(), "static_ik.mot")
    ik = osim.InverseKinematicsTool()
    ik.setModel(model)
    ik.setMarkerDataFileName(trc)
    ik.set_IKTaskSet(tasks)
    ik.setStartTime(WINDOW[0])
    ik.setEndTime(WINDOW[1])
    ik.setOutputMotionFileName(out)
    ik.set_report_errors(False)
    ik.run()
    table = osim.TimeSeriesTable(out)
    mean = {}
    labels = table.getColumnLabels()
    for j, label in enumerate(labels):
        col = table.getDependentColumnAtIndex(j)
        vals = [col[i] for i in range(col.size())]
        mean[label] = sum(vals) / len(vals)
    return mean, table.getTableMetaDataString("inDegrees") == "yes"


def main():
    model_file = os.path.join(DATA, "subject01_simbody.osim")
    trc = os.path.join(DATA, "subject01_static.trc")
    if not os.path.exists(model_file):
        sys.exit(f"{model_file} not found: ../shared/data/subject01-walk must sit beside the clone")
    model = osim.Model(model_file)
    state = model.initSystem()
    posture, degrees = static_posture(model, trc)
    coords = model.getCoordinateSet()
    for i in range(coords.getSize()):
        c = coords.get(i)
        if c.getName() in posture:
            v = posture[c.getName()]
            if degrees and c.getMotionType() == 1:  # rotational
                v = v * 3.141592653589793 / 180.0
            c.setValue(state, v, False)
    model.assemble(state)
    model.realizePosition(state)
    rows = []
    muscles = model.getMuscles()
    for i in range(muscles.getSize()):
        m = muscles.get(i)
        name = m.getName()
        side = name[-1]
        if side not in "rl":
            continue
        for c in COORDS:
            coord = coords.get(f"{c}_{side}")
            arm = m.computeMomentArm(state, coord)
            rows.append((name, f"{c}_{side}", f"{arm:.6f}"))
    axes = []
    children = {"hip_flexion": "femur", "hip_adduction": "femur", "hip_rotation": "femur", "knee_angle": "tibia", "ankle_angle": "talus"}
    for side in "rl":
        for c in COORDS:
            coord = coords.get(f"{c}_{side}")
            body = model.getBodySet().get(f"{children[c]}_{side}")
            q0 = coord.getValue(state)
            mat = lambda r: [[r.get(i, j) for j in range(3)] for i in range(3)]
            r0 = mat(body.getTransformInGround(state).R().asMat33())
            h = 1e-6
            coord.setValue(state, q0 + h, False)
            model.realizePosition(state)
            r1 = mat(body.getTransformInGround(state).R().asMat33())
            coord.setValue(state, q0, False)
            model.realizePosition(state)
            # dR R^T ~ [w]x h for a small rotation: w from the skew part.
            m = [[sum(r1[i][k] * r0[j][k] for k in range(3)) for j in range(3)] for i in range(3)]
            w = [(m[2][1] - m[1][2]) / (2 * h), (m[0][2] - m[2][0]) / (2 * h), (m[1][0] - m[0][1]) / (2 * h)]
            n = sum(v * v for v in w) ** 0.5
            axes.append((f"{c}_{side}", [v / n for v in w]))
    with open(OUT, "w", newline="") as f:
        f.write("# OpenSim 4.6 moment arms (m) of subject01_simbody.osim in the static posture (tests/opensim/subject01_moment_arms.py)\n")
        f.write("# posture (IK of subject01_static.trc 1.0-2.0 s, mean): " + ", ".join(
            f"{k}={posture[k]:.3f}" for k in sorted(posture) if any(k.startswith(c) for c in COORDS + ["pelvis"])) + (" deg" if degrees else " rad") + "\n")
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["muscle", "coordinate", "moment_arm_m"])
        w.writerows(rows)
    with open(OUT_AXES, "w", newline="") as f:
        f.write("# OpenSim 4.6 coordinate axes in ground, static posture of subject01_simbody.osim (tests/opensim/subject01_moment_arms.py)\n")
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["coordinate", "x", "y", "z"])
        for name, a in axes:
            w.writerow([name] + [f"{v:.6f}" for v in a])
    print(f"wrote {OUT} ({len(rows)} rows) and {OUT_AXES}")


if __name__ == "__main__":
    main()
