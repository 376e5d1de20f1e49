"""Seeing the joint move: offscreen frames and videos of logged runs, and the interactive viewer.

`replay` turns a run (in memory or a run directory) into poses of the joint model,
`frames` renders them offscreen with an overlay, `video` encodes them, `viewer` shows them
in MuJoCo's passive viewer. This package is the only place that renders with MuJoCo; the
figures in `jtfsim.plots` never import it.
"""
