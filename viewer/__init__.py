"""The browser viewer of rammer-mj (``rammer-mj view``), built on viser.

Modules: :mod:`viewer.cli` (the subcommand; imports nothing heavy),
:mod:`viewer.app` (the server: Ram and Cancel, the runs), :mod:`viewer.gui` (the page),
:mod:`viewer.runs` (a finished run, its moments), :mod:`viewer.cone` (the band in the cone),
:mod:`viewer.fields` (the input boxes: exact parsing, units, the viewer's limits),
:mod:`viewer.ramjob` (one ram in a thread: progress, cancelling),
:mod:`viewer.framing` and :mod:`viewer.cameras` (each tab's camera on the device),
:mod:`viewer.scene` (the model's geoms as viser nodes, posed per frame),
:mod:`viewer.playback` (the clock and the frame loop), :mod:`viewer.plots` (the
uPlot data), :mod:`viewer.readout` (the result in words) and :mod:`viewer.guard`
(what a browser may change).  Only ``rammer_mj``'s public API is used.

Why the geom conversion is our own and not mjviser's (PyPI, 0.0.x, evaluated):
mjviser merges all geoms of a body into one GLB mesh through trimesh, so the
scene has no node per geom (the tray, the chamber, the driving band cannot be
told apart, shown or tested on their own) and per-geom transparency — the
see-through breech ring, chamber and cylinder barrel that let one watch the
shell and the piston inside — is lost in the merge.  It also brings trimesh
and a Pillow ≥ 12.2 pin as runtime dependencies, a GUI and a simulation loop
of its own, for a model made only of boxes, cylinders and one ellipsoid,
which viser draws natively from a few numbers each.  The conversion here
handles every MuJoCo geom type a compiled model can hold except SDF.

Nothing here is imported by ``import viewer`` beyond this docstring, so the
CLI's plugin hook stays cheap.
"""

__all__: list[str] = []
