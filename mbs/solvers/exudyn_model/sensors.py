"""Sensors of the Exudyn model and the histories read back from them (in the model's coordinates)."""
from __future__ import annotations

import numpy as np

from .bodies import Nodes
from .handle import ExudynModel


def add_sensors(mbs, nodes: Nodes) -> list:
    """Coordinates and velocities of every node, stored internally: [(group, q sensor, q̇ sensor, coords)]."""
    import exudyn as exu
    from exudyn.itemInterface import SensorNode
    sensors = []
    for name, n, c in zip(nodes.names, nodes.numbers, nodes.coords):
        s1 = mbs.AddSensor(SensorNode(name=f"q_{name}", nodeNumber=n, storeInternal=True, writeToFile=False,
                                      outputVariableType=exu.OutputVariableType.Coordinates))
        s2 = mbs.AddSensor(SensorNode(name=f"qt_{name}", nodeNumber=n, storeInternal=True, writeToFile=False,
                                      outputVariableType=exu.OutputVariableType.Coordinates_t))
        sensors.append((name, s1, s2, c))
    return sensors


def read_sensors(em: ExudynModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, qe, q̇e) from the stored sensor data of the last chunk (coordinates in layout order)."""
    ne = em.model.lay.ne
    t = None
    q = qd = None
    for name, s1, s2, c in em.sensors:
        a = np.asarray(em.mbs.GetSensorStoredData(s1))
        b = np.asarray(em.mbs.GetSensorStoredData(s2))
        if t is None:
            t = a[:, 0]
            q = np.zeros((ne, len(t)))
            qd = np.zeros((ne, len(t)))
        q[c] = a[:, 1:1 + len(c)].T
        qd[c] = b[:, 1:1 + len(c)].T
    cc = em.condensed
    if cc is not None:
        tw, qw, vw = cc.take_records()
        k = np.clip(np.searchsorted(tw, t - 1e-6 * cc.h), 0, len(tw) - 1)
        if np.any(np.abs(tw[k] - t) > 1e-6 * cc.h):
            raise AssertionError("condensed case: no state recorded at a sensor time")
        q[cc.w_idx] = qw[:, k]
        qd[cc.w_idx] = vw[:, k]
    return t, q, qd
