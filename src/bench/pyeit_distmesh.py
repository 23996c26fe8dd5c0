"""pyEIT's DistMesh (Persson and Strang 2004) on the unit ball, for `eitmesh bench mesh ball
--pyeit`: times pyeit.mesh.distmesh.build alone (not Python's start or the imports) and
writes, as text, a line "seconds nodes tets version", then the nodes, then the tets.

Usage: python3 pyeit_distmesh.py H0 OUT
"""
import sys
import time
from importlib.metadata import version

import numpy as np
from pyeit.mesh import distmesh, shape

h0, out = float(sys.argv[1]), sys.argv[2]
start = time.perf_counter()
p, t = distmesh.build(shape.ball, shape.area_uniform, h0=h0, bbox=[[-1.2] * 3, [1.2] * 3])
seconds = time.perf_counter() - start
with open(out, "w") as f:
    f.write(f"{seconds} {len(p)} {len(t)} {version('pyeit')}\n")
    np.savetxt(f, p, fmt="%.17g")
    np.savetxt(f, t, fmt="%d")
