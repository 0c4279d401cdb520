"""Real scanned layouts from top-down semantic maps in the SemExp / PONI format (Gibson ObjectNav).

SemExp (Chaplot et al., NeurIPS 2020) and the methods built on it (PONI, L3MVN, ...) ship, per split, a
bz2-compressed pickle ``<split>_info.pbz2`` of top-down semantic maps and one episode file per scene,
``content/<scene>_episodes.json.gz``, side by side in the split's folder. This module reads both and
builds, per scene and floor, a :class:`~semnav.sim.house.House` (id ``"<scene>#<floor>"``) and our
:class:`~semnav.sim.episodes.EpisodeSpec` s on it. See ``docs/semmap.md`` for the whole story.

**The format.** ``{scene: {floor_id: {"floor_height": m, "sem_map": (16, H, W) 0/1, "origin": (2,) cm}}}``.
Cells are 5 cm. Channel 0 is the navigable floor (a speckled point sampling of the navigation mesh that
already keeps the agent's clearance from walls and objects), channels 1-6 the goal categories in SemExp's
order (chair, couch, potted plant, bed, toilet, tv; an episode's ``object_id`` is channel - 1), channels
7-15 other objects. A habitat position (x, y, z) (y up) lies in cell
``row = floor((x - origin[1] / 100) * 20)``, ``col = floor((z - origin[0] / 100) * 20)``.

**Frames.** Our world frame is x-y floor plane, z up (right-handed, yaw counter-clockwise from +x). A
habitat point (x, y, z) becomes ``(x, y, z)_ours = (z, x, y - floor_height)``: a cyclic permutation of the
axes, so a proper rotation (no mirror) that also makes the map array our occupancy grid as it is (rows
along +y, columns along +x): cell (row, col) covers world x in ``[origin[0] / 100 + col * 0.05, + 0.05)``
and y in ``[origin[1] / 100 + row * 0.05, + 0.05)``. A start rotation ``[w, x, y, z]`` (numpy-quaternion
order, a rotation about habitat's +y) turns the agent's forward -z into a habitat direction whose
``(z, x)`` components give our heading: for a pure rotation by θ about +y, **yaw = θ + π**.

**The built world** (one floor):

* navigable reference: channel 0 closed morphologically (dilation then erosion, ``closing_cells``);
* objects: one oriented box (``cv2.minAreaRect`` of the cells) per 8-connected component of each object
  channel with at least ``min_object_cells`` cells; heights from :data:`PLACEMENTS`; objects with a front
  (chair, sofa, bed, toilet, tv, appliances) turn it (local +x) towards the most open floor;
* walls: every cell whose centre lies farther than ``agent_radius + 0.025`` m from the closed channel 0
  and farther than ``object_clearance`` from every object cell, and every cell of a separator
  (:func:`separators`: the middle of a non-navigable strip parting navigable floor, such as a wall
  thinner than two radii plus channel 0's own clearance, or a pillar) that the other walls and the
  objects leave open to the robot (a separator piece with a cell farther than the radius plus half a
  cell from them all), object cells excepted; islands of
  fewer than ``min_wall_cells`` cells left out; decomposed into rectangles, each a
  :class:`~semnav.sim.house.Wall` of ``wall_height``. Channel 0 already keeps the agent's clearance, and
  our occupancy grid inflates every obstacle by the agent's radius again (a cell is navigable when its
  centre's distance to the nearest obstacle cell centre, less half a cell, exceeds the radius): putting the
  walls one radius beyond channel 0 makes the built world's navigable cells channel 0 again
  (:func:`navigable_agreement` measures it), where walls on channel 0's own edge would shrink it by a
  second radius. Where channel 0 keeps less clearance than our radius, a wall between two rooms lies
  nearer than a radius to both: the separators wall it (a leak through it would be worse than the
  navigable cells lost beside it). The band around objects keeps walls off their boxes (which may reach
  past their cells) and their sides in sight; it is thinner than a radius, so no navigable pocket appears
  there;
* one room (``living_room``, the map has no rooms) covering the floor's cells plus ``margin``; the ceiling
  is the rooms' wall height.

Everything the maps do not hold is approximated: see ``docs/semmap.md``.

**Loading untrusted pickles.** The info file is read with :class:`RestrictedUnpickler`: only the globals
numpy arrays and scalars need (numpy 1.x ``numpy.core`` and numpy 2 ``numpy._core`` names alike) and a few
builtin containers can be loaded; any other global is refused with a one-line
:class:`~semnav.errors.SemMapFormatError` naming the file and the global, so a pickle from the internet
cannot run code.

Modules: :mod:`~semnav.datasets.semmap.maps` (the format, the unpickler, the frames),
:mod:`~semnav.datasets.semmap.build` (the built world), :mod:`~semnav.datasets.semmap.source` (the house
source and its identity), :mod:`~semnav.datasets.semmap.episodes` (the episode files).
"""
