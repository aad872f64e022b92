"""A fitted tracker calibration written out: the calibrated arm as a URDF, the estimator with joblib."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation
from sklearn.utils.validation import check_is_fitted

from ik_env import ChainGeometry
from ik_env.urdf import urdf_text
from learners._rigid import rigid
from learners._tracker_calibration import TrackerCalibration

__all__ = ["export_calibration"]


def export_calibration(calibration: TrackerCalibration, folder: str | os.PathLike[str]) -> dict[str, Path]:
    """Write the calibrated arm as ``calibrated.urdf`` and the fitted calibration as ``calibration.joblib``.

    The URDF (:func:`ik_env.urdf.urdf_text`, primitive shapes) has the calibrated joint origins,
    the encoder offsets folded into them (a reading of 0 is the calibrated zero), and a fixed link
    ``tool0`` at the measured tool frame (``target="pose"``; the flange otherwise): loaded with
    ``ik_env.load_urdf`` its forward kinematics is the calibrated model's, in the arm's base frame.
    The joblib file holds the whole estimator (registration, points, parameters).

    Returns
    -------
    dict of str to Path
        ``{"urdf": ..., "model": ...}``.
    """
    from joblib import dump

    check_is_fitted(calibration)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    g = calibration.calibrated_geometry_
    origins, _, flange = np.array(g.origins), None, np.array(g.flange)
    for i in range(6):
        c, s = np.cos(g.theta_offset[i]), np.sin(g.theta_offset[i])
        turn = np.eye(4)
        turn[:2, :2] = [[c, -s], [s, c]]
        origins[i] = origins[i] @ turn
    zeroed = ChainGeometry(
        origins=origins, axes=np.tile([0.0, 0.0, 1.0], (6, 1)), flange=flange, joint_limits=g.joint_limits, name=g.name
    )
    tool = rigid(np.asarray(g.tool_rotation), np.asarray(g.tool_translation))
    text = urdf_text(zeroed)
    rpy = Rotation.from_matrix(tool[:3, :3]).as_euler("xyz")
    joint = (
        '<link name="tool0"/>\n<joint name="tool0_joint" type="fixed"><parent link="frame6"/><child link="tool0"/>'
        f'<origin xyz="{" ".join(f"{float(v):.17g}" for v in tool[:3, 3])}" '
        f'rpy="{" ".join(f"{float(v):.17g}" for v in rpy)}"/></joint>\n'
    )
    text = text.replace("</robot>", joint + "</robot>")
    paths = {"urdf": folder / "calibrated.urdf", "model": folder / "calibration.joblib"}
    paths["urdf"].write_text(text)
    dump(calibration, paths["model"])
    return paths
