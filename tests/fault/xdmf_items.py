"""The HDF5 items an XDMF index lists (shared by tests/fault/run_faults.py and tests/fault/chaos.py)."""
import os
import xml.etree.ElementTree as ET


def xdmf_items(path):
    """(steps, items): the number of steps (Uniform grids) of an XDMF file and "h5 file:dataset:dims" of every HDF
    DataItem of every step, the arguments of tests/fault/h5_readback.c."""
    items = []
    root = ET.parse(path).getroot()
    steps = 0
    for grid in root.iter("Grid"):
        if grid.get("GridType") != "Uniform":
            continue
        steps += 1
        for di in grid.iter("DataItem"):
            if di.get("Format") == "HDF":
                f, dset = di.text.strip().split(":", 1)
                items.append("%s:%s:%s" % (os.path.join(os.path.dirname(path), f), dset,
                                           "x".join(di.get("Dimensions").split())))
    return steps, items
