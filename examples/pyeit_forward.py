"""pyEIT's forward solve on an eitmesh mesh: mesh_pyeit.npz as it is, no glue.

    python examples/pyeit_forward.py OUT/mesh_pyeit.npz

Adjacent current patterns (1 mA in through electrode k+1, out through k, in the order of
electrodes.json), σ = 0.3 S/m, pyEIT's point-electrode model; prints the electrode
potentials of the first pattern (V, mean zero). Coordinates are in metres.
"""
import sys

import numpy as np
from pyeit.eit.fem import Forward
from pyeit.mesh import PyEITMesh

data = np.load(sys.argv[1] if len(sys.argv) > 1 else "demo/mesh_pyeit.npz")
mesh = PyEITMesh(node=data["node"], element=data["element"], perm=0.3,
                 el_pos=data["el_pos"], ref_node=int(data["ref_node"]))
fwd = Forward(mesh)
n = len(mesh.el_pos)
current = 1e-3
potentials = np.array([fwd.solve(np.array([(k + 1) % n, k]))[mesh.el_pos] * current for k in range(n)])
potentials -= potentials.mean(axis=1, keepdims=True)
print(f"{n} electrodes (marker IDs {data['electrode_ids'].tolist()}), {mesh.n_elems} tets")
print("pattern 1, electrode potentials (V):", np.array2string(potentials[0], precision=4))
np.savetxt(sys.argv[2], potentials, delimiter=",") if len(sys.argv) > 2 else None
