#!/usr/bin/env python3
"""Writes tests/fuzz/hdf5_corpus/: small HDF5 cylinder tables for hdf5_fuzz to start
from. What `cylcast convert` writes (float32, caps as uint8), and what h5py writes
that it does not: float64, big-endian floats, booleans (an enumeration), chunked and
gzip-compressed datasets, a user block before the superblock, the newest file format,
and tables the reader refuses (a wrong shape, a missing dataset, integers).

Usage: tests/fuzz/make_hdf5_corpus.py BUILD/cylcast
"""
import os
import subprocess
import sys

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "hdf5_corpus")

BASE = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 2, 2]], dtype=np.float64)
TOP = BASE + [[0, 0, 1], [1, 0, 0], [0, 1, 1], [0.5, 0, 0]]
RADIUS = np.array([0.5, 0.25, 1, 0.125])
COLOR = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [0.5, 0.5, 0.5]])
CAPS = np.array([True, False, True, False])


def table(name, dtype=np.float64, compression=None, chunks=None, userblock=0, libver=None, **sets):
    columns = dict(base=BASE, top=TOP, radius=RADIUS, color=COLOR, caps=CAPS)
    columns.update(sets)
    with h5py.File(os.path.join(OUT, name), "w", userblock_size=userblock, libver=libver) as f:
        for key, values in columns.items():
            if values is None:
                continue
            values = np.asarray(values)
            kind = values.dtype if values.dtype == bool or values.dtype.kind in "iu" else dtype
            f.create_dataset(key, data=values.astype(kind), compression=compression,
                             chunks=chunks and (2,) + values.shape[1:])


def converted(cylcast):
    scene = os.path.join(HERE, "..", "..", "scenes", "demo.json")
    subprocess.run([cylcast, "convert", scene, "-o", os.path.join(OUT, "convert_demo.h5")], check=True,
                   stdout=subprocess.DEVNULL)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    os.makedirs(OUT, exist_ok=True)
    converted(sys.argv[1])
    table("float64.h5")
    table("float32.h5", dtype=np.float32)
    table("bigendian.h5", dtype=">f8")
    table("plain.h5", color=None, caps=None)
    table("intcaps.h5", caps=CAPS.astype(np.int32))
    table("chunked_gzip.h5", compression="gzip", chunks=True)
    table("userblock.h5", userblock=512)
    table("latest.h5", libver="latest")
    table("bad_shape.h5", base=np.zeros((4, 4)))
    table("bad_missing.h5", radius=None)
    table("bad_integers.h5", radius=np.ones(4, dtype=np.int32))


main()
