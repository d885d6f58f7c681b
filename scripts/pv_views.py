#!/usr/bin/env pvpython
"""3D views of a lamina wall output (wall.xdmf) with ParaView, offscreen (docs/cases.md "Figures").

Run through Xvfb with a 24-bit screen (ParaView from Debian needs it; --force-offscreen-rendering crashes):
  xvfb-run -a -s "-screen 0 1920x1080x24" pvpython scripts/pv_views.py --xdmf out/x/wall.xdmf --time 0.3 \
      --out fig.png [--scale 50] [--color magnitude|axial|radial] [--clip ANGLE] [--slices z1,z2,...]
      [--view side|front|interior|exterior] [--title TEXT] [--range lo,hi]

--clip ANGLE   keep the half of the wall on the side of the plane through the axis at ANGLE degrees
               (the paper's longitudinal clips: figures 3 and 10 clip along the probe line).
--slices z,..  cross sections at these z (figures 13 and 15), laid out side by side in one image.
--view         camera: side (look along -y at the x-z plane, flow left to right), front (look along +z),
               exterior (side, whole wall), interior (side view of the half-wall seen from inside the lumen).
The time shown is the output step nearest to --time; its value is printed in the title.
Deformation: the mesh is warped by displacement x --scale (the paper magnifies by 15 or 50)."""
import argparse
import math
import sys

from paraview.simple import (  # noqa: F401  (pvpython provides paraview.simple)
    Calculator, Clip, ColorBy, GetActiveViewOrCreate, GetAnimationScene, GetColorTransferFunction,
    GetScalarBar, Render, ResetCamera, SaveScreenshot, Show, Slice, Text, Transform, WarpByVector, Xdmf3ReaderS)


def parse():
    ap = argparse.ArgumentParser()
    ap.add_argument("--xdmf", required=True)
    ap.add_argument("--time", type=float, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--scale", type=float, default=50.0)
    ap.add_argument("--color", default="magnitude", choices=["magnitude", "axial", "radial"])
    ap.add_argument("--clip", type=float, default=None)
    ap.add_argument("--slices", default="")
    ap.add_argument("--view", default="side", choices=["side", "front", "exterior", "interior"])
    ap.add_argument("--title", default="")
    ap.add_argument("--range", default="")
    ap.add_argument("--size", default="1600,700")
    return ap.parse_args()


def nearest_time(reader, t):
    times = list(reader.TimestepValues) if reader.TimestepValues else [0.0]
    return min(times, key=lambda s: abs(s - t))


def scalar_field(src, color):
    """Calculator producing the coloured scalar 'c' from the nodal displacement."""
    calc = Calculator(Input=src)
    calc.ResultArrayName = "c"
    if color == "magnitude":
        calc.Function = "mag(displacement)"
    elif color == "axial":
        calc.Function = "displacement_Z"
    else:  # radial: (x d_x + y d_y) / r on the reference coordinates
        calc.Function = "(coordsX*displacement_X+coordsY*displacement_Y)/sqrt(coordsX^2+coordsY^2+1e-30)"
    return calc


def half_clip(src, angle_deg):
    """Keep the half-space on the side of the plane through the z axis at angle_deg (normal in the x-y
    plane, perpendicular to the direction (cos a, sin a, 0))."""
    a = math.radians(angle_deg)
    clip = Clip(Input=src)
    clip.ClipType = "Plane"
    clip.ClipType.Origin = [0.0, 0.0, 0.0]
    clip.ClipType.Normal = [-math.sin(a), math.cos(a), 0.0]
    clip.Invert = 1
    return clip


def slices(src, zs, spacing):
    """Cross sections at zs, each moved to z = 0 and shifted along x so they lie side by side."""
    out = []
    for k, z in enumerate(zs):
        s = Slice(Input=src)
        s.SliceType = "Plane"
        s.SliceType.Origin = [0.0, 0.0, z]
        s.SliceType.Normal = [0.0, 0.0, 1.0]
        tr = Transform(Input=s)
        tr.Transform = "Transform"
        tr.Transform.Translate = [k * spacing, 0.0, -z]
        out.append(tr)
    return out


def camera(view, v, angle):
    """Camera for a view. With a clip at angle a the cut plane has the normal n = (-sin a, cos a, 0) and the
    kept half lies on its -n side: the camera looks from +n at the cut face and the far half-wall's inner
    surface (the paper's longitudinal clips and its views "from the interior of the fluid domain")."""
    a = math.radians(angle if angle is not None else 0.0)
    n = [-math.sin(a), math.cos(a), 0.0]
    up = [math.cos(a), math.sin(a), 0.0]
    if view == "front":
        v.CameraPosition, v.CameraViewUp = [0, 0, 10], [0, 1, 0]
    elif view == "exterior":
        v.CameraPosition, v.CameraViewUp = [-10 * n[0], -10 * n[1], 0], up
    else:  # side / interior: from +n, flow along +z drawn left to right
        v.CameraPosition, v.CameraViewUp = [10 * n[0], 10 * n[1], 0], up
    v.CameraFocalPoint = [0, 0, 0]


def fit(v, shown, t, aspect, front):
    """Zoom the parallel projection to the data: ResetCamera fits the bounding sphere, which leaves a long
    tube small in a wide image. Width runs along z (side views) or x (front views of the sections)."""
    lo, hi = [float("inf")] * 3, [-float("inf")] * 3
    for s in shown:
        s.UpdatePipeline(t)
        b = s.GetDataInformation().GetBounds()
        for k in range(3):
            lo[k], hi[k] = min(lo[k], b[2 * k]), max(hi[k], b[2 * k + 1])
    if lo[0] > hi[0]:
        return
    if front:
        width, height = hi[0] - lo[0], hi[1] - lo[1]
    else:
        width, height = hi[2] - lo[2], max(hi[0] - lo[0], hi[1] - lo[1])
    v.CameraParallelScale = 0.55 * max(height, width / aspect)
    c = [(lo[k] + hi[k]) / 2 for k in range(3)]
    d = [v.CameraPosition[k] - v.CameraFocalPoint[k] for k in range(3)]
    v.CameraFocalPoint = c
    v.CameraPosition = [c[k] + d[k] for k in range(3)]


def main():
    a = parse()
    reader = Xdmf3ReaderS(FileName=[a.xdmf])
    reader.UpdatePipelineInformation()
    t = nearest_time(reader, a.time)
    scene = GetAnimationScene()
    scene.UpdateAnimationUsingDataTimeSteps()
    scene.AnimationTime = t
    src = scalar_field(reader, a.color)
    warp = WarpByVector(Input=src)
    warp.Vectors = ["POINTS", "displacement"]
    warp.ScaleFactor = a.scale
    last = half_clip(warp, a.clip) if a.clip is not None else warp
    w, h = (int(s) for s in a.size.split(","))
    v = GetActiveViewOrCreate("RenderView")
    v.ViewSize = [w, h]
    if hasattr(v, "UseColorPaletteForBackground"):
        v.UseColorPaletteForBackground = 0
    v.Background = [1, 1, 1]
    v.OrientationAxesVisibility = 1
    zs = [float(z) for z in a.slices.split(",") if z.strip()]
    b = reader.GetDataInformation().GetBounds()
    spacing = 1.25 * max(b[1] - b[0], b[3] - b[2])
    shown = slices(last, zs, spacing) if zs else [last]
    lut = GetColorTransferFunction("c")
    lut.ApplyPreset("Jet", True)
    for s in shown:
        d = Show(s, v)
        ColorBy(d, ("POINTS", "c"))
        d.SetScalarBarVisibility(v, True)
    if a.range:
        lo, hi = (float(x) for x in a.range.split(","))
        lut.RescaleTransferFunction(lo, hi)
    else:
        lo, hi = float("inf"), -float("inf")
        for s in shown:
            s.UpdatePipeline(t)
            if "c" in s.PointData.keys():
                r = s.PointData["c"].GetRange()
                lo, hi = min(lo, r[0]), max(hi, r[1])
        if lo > hi:
            lo, hi = 0.0, 1.0
        lut.RescaleTransferFunction(lo, hi if hi > lo else lo + 1e-30)
    label = {"magnitude": "|d| (cm)", "axial": "d_z (cm)", "radial": "d_r (cm)"}[a.color]
    bar = GetScalarBar(lut, v)
    bar.Title, bar.ComponentTitle = label, ""
    bar.TitleColor, bar.LabelColor = [0, 0, 0], [0, 0, 0]
    txt = Text(Text="%s  t = %.4g s  (%s, deformation x%g)" % (a.title, t, label, a.scale))
    td = Show(txt, v)
    td.Color = [0, 0, 0]
    td.FontSize = 14
    camera("front" if zs else a.view, v, a.clip)
    v.CameraParallelProjection = 1
    ResetCamera(v)
    fit(v, shown, t, w / float(h), bool(zs))
    Render(v)
    SaveScreenshot(a.out, v, ImageResolution=[w, h])
    print("pv_views: wrote %s (t = %g)" % (a.out, t))
    return 0


if __name__ == "__main__":
    sys.exit(main())
