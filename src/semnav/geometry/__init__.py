"""Grid geometry shared by the agent's planning and the simulator's ground truth.

* :mod:`~semnav.geometry.fmm`: the one fast-marching core (scikit-fmm): geodesic distances in
  metres over traversable (row, col) cells, from source cells or from one cell centre.

This package is a leaf: it imports no other semnav package (planning and sim both import it).
"""
