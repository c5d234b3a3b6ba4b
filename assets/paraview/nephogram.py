"""Render a run's von Mises nephogram with ParaView, without a GUI.

    pvpython assets/paraview/nephogram.py RUN_DIR [FIELD] [OUT.png]

Opens RUN_DIR/ice.pvd (the time series icemill writes) and RUN_DIR/propeller.pvd, goes to
the last frame, colours the ice by FIELD (default von_mises; any cell field of the frames:
pressure, plastic_strain, state, hourglass_energy) and saves OUT.png (default
RUN_DIR/nephogram.png). Debian's ParaView needs an X server even to render off screen:
run it under Xvfb (see the README).
"""

import os
import sys

from paraview.simple import (
    ColorBy,
    GetActiveViewOrCreate,
    GetAnimationScene,
    GetColorTransferFunction,
    PVDReader,
    ResetCamera,
    SaveScreenshot,
    Show,
)

if len(sys.argv) < 2:
    sys.exit(__doc__)
run = sys.argv[1]
field = sys.argv[2] if len(sys.argv) > 2 else "von_mises"
out = sys.argv[3] if len(sys.argv) > 3 else os.path.join(run, "nephogram.png")

ice = PVDReader(FileName=os.path.join(run, "ice.pvd"))
scene = GetAnimationScene()
scene.UpdateAnimationUsingDataTimeSteps()
times = list(ice.TimestepValues)
last = times[-1]
scene.AnimationTime = last
view = GetActiveViewOrCreate("RenderView")
view.ViewSize = [1200, 800]
shown = Show(ice, view)
ColorBy(shown, ("CELLS", field))
shown.RescaleTransferFunctionToDataRange(True, False)
shown.SetScalarBarVisibility(view, True)
GetColorTransferFunction(field).ApplyPreset("Jet", True)
propeller = os.path.join(run, "propeller.pvd")
if os.path.exists(propeller):
    blades = Show(PVDReader(FileName=propeller), view)
    ColorBy(blades, None)
    blades.DiffuseColor = [0.75, 0.75, 0.78]
view.CameraPosition = [-0.6, -0.5, 0.5]
view.CameraFocalPoint = [0.0, 0.0, 0.1]
view.CameraViewUp = [0.0, 0.0, 1.0]
ResetCamera(view)
SaveScreenshot(out, view, ImageResolution=[1200, 800])
print(f"{out}: {field} at t = {last} s")
