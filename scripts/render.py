"""Renders a ferro run to PNG frames with ParaView, headless:

    xvfb-run -a -s "-screen 0 1280x720x24 -noreset" pvbatch scripts/render.py RUN_DIR \
        [--out DIR] [--frames all|last|N,M,...] [--color velocity|pressure|density]
        [--movie [FILE.mp4]] [--fps N]

--movie renders every frame and encodes them to an H.264 mp4 (default RUN_DIR/render/RUN.mp4)
with ffmpeg (Debian: apt-get install ffmpeg), at the run's frame rate (output.fps from
run.json) unless --fps says otherwise; the PNG frames stay beside it.

Without a surface, particles are drawn as point sprites coloured by |velocity| (or the chosen
array). With DIR/surface.pvd (the displaced surface when the case has [spikes]) the surface is
drawn shaded instead, as a dark glossy liquid (--color surface, the default then) or coloured
by |H| (--color H); --particles adds the particles. Seeds (seeds.pvd) are small red spheres,
field lines (fieldlines.pvd) tubes coloured by |H| on a log scale, the container a grey
outline with its floor, the magnet bodies (magnets.pvd) steel grey with the north face red and
the south face blue. The camera frames the container, the liquid and the magnets, or is the
case's [view] (run.json "view"). Writes DIR/frame_NNNN.png (default RUN_DIR/render/).
"""

import argparse
import math
import os
import shutil
import subprocess
import sys


def fail(msg):
    """A clear message and exit 2, before ParaView loads (pvbatch's own exit would hide it)."""
    print("render.py: " + msg, file=sys.stderr, flush=True)
    os._exit(2)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run")
    ap.add_argument("--out", default=None)
    ap.add_argument("--frames", default="last")
    ap.add_argument("--color", default=None)
    ap.add_argument("--particles", action="store_true")
    ap.add_argument("--no-seeds", action="store_true")
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--movie", nargs="?", const="", default=None,
                    help="also encode every frame to an mp4 (ffmpeg)")
    ap.add_argument("--fps", type=float, default=None, help="movie frame rate (default: the run's)")
    args = ap.parse_args()
    run = os.path.abspath(args.run)
    pvd = os.path.join(run, "particles.pvd")
    if not os.path.isdir(run):
        fail("%s: no such folder (give the output folder of `ferro run`)" % args.run)
    if not os.path.isfile(pvd) or not os.path.isfile(os.path.join(run, "run.json")):
        fail("%s: not a ferro run (no particles.pvd and run.json; give the output folder of "
             "`ferro run`)" % args.run)
    if not (len(args.size.split("x")) == 2 and all(v.isdigit() and int(v) > 0
                                                   for v in args.size.split("x"))):
        fail("--size %s: expected WIDTHxHEIGHT in pixels, e.g. 1280x720" % args.size)
    movie = None
    if args.movie is not None:
        ffmpeg = shutil.which("ffmpeg")
        if not ffmpeg:
            fail("--movie needs ffmpeg, which is not on PATH (Debian: apt-get install ffmpeg; "
                 "scripts/setup.sh installs it); the PNG frames alone need no --movie")
        fps = args.fps
        if fps is None:  # the run's own rate: the spacing of its first two frames
            import re
            t = [float(v) for v in re.findall(r'timestep="([^"]+)"', open(pvd).read())]
            fps = 1.0 / (t[1] - t[0]) if len(t) > 1 and t[1] > t[0] else 30.0
        if not fps > 0:
            fail("--fps %s: must be > 0" % args.fps)
        movie = (ffmpeg, fps, os.path.abspath(args.movie) if args.movie else None)
        args.frames = "all"
    out = os.path.abspath(args.out or os.path.join(run, "render"))
    os.makedirs(out, exist_ok=True)
    if movie and movie[2] is None:
        movie = (movie[0], movie[1], os.path.join(out, os.path.basename(run) + ".mp4"))
    args.movie_spec = movie

    from paraview import simple as pv

    w, h = (int(v) for v in args.size.split("x"))
    view = pv.CreateRenderView()
    view.ViewSize = [w, h]
    view.Background = [1, 1, 1]
    view.OrientationAxesVisibility = 0
    try:
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass

    parts = pv.PVDReader(FileName=pvd)
    times = list(parts.TimestepValues) if parts.TimestepValues else [0.0]
    surf_pvd = os.path.join(run, "surface.pvd")
    surface = pv.PVDReader(FileName=surf_pvd) if os.path.isfile(surf_pvd) else None
    if args.color is None:
        args.color = "surface" if surface else "velocity"
    lut = None
    if surface:
        # Smooth shading: point normals ParaView knows as such (feature angle 60 degrees keeps
        # the spike tips sharp).
        shaded = pv.GenerateSurfaceNormals(Input=surface)
        shaded.FeatureAngle = 60
        sd = pv.Show(shaded, view)
        sd.Interpolation = "Gouraud"
        if args.color in ("surface", "particles"):
            # Ferrofluid is black and wet: almost no diffuse light, a bright tight highlight.
            sd.ColorArrayName = ["POINTS", ""]
            sd.DiffuseColor = [0.05, 0.05, 0.06]
            sd.AmbientColor = [0.0, 0.0, 0.0]
            sd.Specular = 0.8
            sd.SpecularPower = 40
            sd.SpecularColor = [1.0, 1.0, 1.0]
        else:
            sd.Specular = 0.35
            sd.SpecularPower = 25
            pv.ColorBy(sd, ("POINTS", "|H|"))
            sl = pv.GetColorTransferFunction("|H|")
            sl.ApplyPreset("Inferno (matplotlib)", True)
    seeds_pvd = os.path.join(run, "seeds.pvd")
    if os.path.isfile(seeds_pvd) and not args.no_seeds:
        seeds = pv.PVDReader(FileName=seeds_pvd)
        ed = pv.Show(seeds, view)
        ed.SetRepresentationType("Points")
        ed.PointSize = 7
        ed.RenderPointsAsSpheres = 1
        ed.ColorArrayName = ["POINTS", ""]
        ed.DiffuseColor = ed.AmbientColor = [0.9, 0.15, 0.1]
    if surface and not args.particles:
        return_parts = None
    else:
        return_parts = parts
    if return_parts is None:
        render_frames(pv, view, run, out, parts, times, args, w, h, None, None, surface)
        return
    disp = pv.Show(parts, view)
    disp.SetRepresentationType("Points")
    disp.PointSize = 4
    disp.RenderPointsAsSpheres = 1
    if args.color == "surface":
        args.color = "velocity"
    vector = args.color in ("velocity", "H", "M", "magnetic_force")
    pv.ColorBy(disp, ("POINTS", args.color, "Magnitude") if vector else ("POINTS", args.color))
    lut = pv.GetColorTransferFunction(args.color)
    lut.ApplyPreset("Viridis (matplotlib)", True)
    bar = pv.GetScalarBar(lut, view)
    units = {"velocity": " [m/s]", "H": " [A/m]", "M": " [A/m]", "magnetic_force": " [N]",
             "pressure": " [Pa]", "density": " [kg/m^3]"}
    bar.Title = ("|%s|" % args.color if vector else args.color) + units.get(args.color, "")
    bar.ComponentTitle = ""
    bar.TitleColor = bar.LabelColor = [0, 0, 0]
    disp.SetScalarBarVisibility(view, True)
    render_frames(pv, view, run, out, parts, times, args, w, h, disp, lut, surface)


def run_record(run):
    """The run's run.json as a dict ({} if it cannot be read)."""
    import json
    try:
        return json.load(open(os.path.join(run, "run.json")))
    except (OSError, ValueError):
        return {}


def container_bounds(pv, run, record):
    """The container's interior box (run.json "domain"; for older runs the wall particles'
    bounds, which also hold any magnet body's particles); None without either."""
    try:
        d = record["domain"]
        lo, hi = d["min_m"], d["max_m"]
        return [lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]]
    except (KeyError, TypeError, IndexError):
        pass
    for name in ("boundary.vtu", "boundary.vtp"):
        path = os.path.join(run, name)
        if os.path.isfile(path):
            src = pv.OpenDataFile(path)
            src.UpdatePipeline()
            b = list(src.GetDataInformation().GetBounds())
            return b if b[1] > b[0] else None
    return None


def bounds_at(src, t):
    """A source's bounds at time t; None without the source or when it is empty."""
    if src is None:
        return None
    src.UpdatePipeline(t)
    b = list(src.GetDataInformation().GetBounds())
    return b if b[1] >= b[0] else None


def union(a, e):
    """The box around two boxes [x0, x1, y0, y1, z0, z1], either of them None."""
    if e is None or a is None:
        return a if e is None else list(e)
    return [min(a[0], e[0]), max(a[1], e[1]), min(a[2], e[2]), max(a[3], e[3]),
            min(a[4], e[4]), max(a[5], e[5])]


def render_frames(pv, view, run, out, parts, times, args, w, h, disp, lut, surface):
    record = run_record(run)
    box = container_bounds(pv, run, record)
    if box is not None:
        # The container: a grey outline, and its floor as a light plane the liquid stands on.
        wd = pv.Show(pv.Box(XLength=box[1] - box[0], YLength=box[3] - box[2],
                            ZLength=box[5] - box[4], Center=[(box[0] + box[1]) / 2,
                                                             (box[2] + box[3]) / 2,
                                                             (box[4] + box[5]) / 2]), view)
        wd.SetRepresentationType("Outline")
        wd.ColorArrayName = ["POINTS", ""]
        wd.DiffuseColor = wd.AmbientColor = [0.55, 0.55, 0.55]
        floor = pv.Plane(Origin=[box[0], box[2], box[4]], Point1=[box[1], box[2], box[4]],
                         Point2=[box[0], box[3], box[4]])
        fd = pv.Show(floor, view)
        fd.ColorArrayName = ["POINTS", ""]
        fd.DiffuseColor = fd.AmbientColor = [0.78, 0.78, 0.76]

    # The magnet bodies (magnets.pvd): steel grey, the north face red and the south face blue.
    mags = None
    mags_pvd = os.path.join(run, "magnets.pvd")
    if os.path.isfile(mags_pvd):
        mags = pv.PVDReader(FileName=mags_pvd)
        md = pv.Show(mags, view)
        md.Interpolation = "Flat"
        md.Specular = 0.5
        md.SpecularPower = 40
        pv.ColorBy(md, ("POINTS", "pole"))
        pl = pv.GetColorTransferFunction("pole")
        pl.RGBPoints = [-1.0, 0.16, 0.30, 0.72, -0.5, 0.45, 0.46, 0.50, 0.5, 0.45, 0.46, 0.50,
                        1.0, 0.78, 0.14, 0.12]
        pl.RescaleTransferFunction(-1.0, 1.0)
        try:
            pl.AutomaticRescaleRangeMode = "Never"
        except AttributeError:
            pass
        md.SetScalarBarVisibility(view, False)

    # Field lines (fieldlines.pvd) as tubes coloured by |H| on a log scale.
    lines_pvd = os.path.join(run, "fieldlines.pvd")
    lines = None
    if os.path.isfile(lines_pvd):
        lines = pv.PVDReader(FileName=lines_pvd)
        lines.UpdatePipeline(times[0])
        lb = box or lines.GetDataInformation().GetBounds()
        tube = pv.Tube(Input=lines)
        # Thin against the container (the lines reach far beyond it).
        tube.Radius = 0.0025 * max(lb[1] - lb[0], lb[3] - lb[2], lb[5] - lb[4])
        td = pv.Show(tube, view)
        pv.ColorBy(td, ("POINTS", "|H|"))
        hl = pv.GetColorTransferFunction("|H|")
        hl.ApplyPreset("Inferno (matplotlib)", True)
        try:
            hl.UseLogScale = 1
        except AttributeError:
            pass
        hb = pv.GetScalarBar(hl, view)
        hb.Title = "field line |H| [A/m]"
        hb.ComponentTitle = ""
        hb.TitleColor = hb.LabelColor = [0, 0, 0]
        hb.WindowLocation = "Any Location"
        hb.Position = [0.02, 0.1]
        td.SetScalarBarVisibility(view, True)

    # Frame the scene at its last frame: the container (or the particles without one), the
    # liquid's surface and the magnet bodies, not the field lines, which reach far. z is up in
    # ferro (gravity -z): look from the front-left, above, so the surface and its spikes show.
    b = union(box or bounds_at(parts, times[-1]), bounds_at(surface, times[-1]))
    b = union(b, bounds_at(mags, times[-1]))
    c = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2]
    r = 0.5 * math.sqrt((b[1] - b[0]) ** 2 + (b[3] - b[2]) ** 2 + (b[5] - b[4]) ** 2)
    look = [-0.7, -2.0, 1.5]
    n = math.sqrt(sum(v * v for v in look))
    # Far enough that the box's bounding sphere fits the vertical view angle (30 degrees).
    dist = 0.95 * r / math.sin(math.radians(15.0))
    view.CameraFocalPoint = c
    view.CameraPosition = [c[k] + dist * look[k] / n for k in range(3)]
    view.CameraViewUp = [0, 0, 1]
    view.CameraViewAngle = 30
    # A key light behind and above the scene, where a level surface mirrors it into the
    # camera: the wet sheen of a ferrofluid (the camera's headlight stays on as fill).
    try:
        key = pv.AddLight(view=view)
        key.Coords = "Scene"
        mirror = [-look[0], -look[1], look[2]]  # the view direction mirrored in a level surface
        key.Position = [c[k] + 6 * r * mirror[k] / n for k in range(3)]
        key.FocalPoint = c
        key.Intensity = 0.7
    except AttributeError:
        pass
    camera = record.get("view")
    if camera:  # the case's [view]
        view.CameraPosition = camera["position"]
        view.CameraFocalPoint = camera["focal_point"]
        view.CameraViewUp = camera["up"]
        view.CameraViewAngle = camera["view_angle_deg"]

    if args.frames == "all":
        pick = list(range(len(times)))
    elif args.frames == "last":
        pick = [len(times) - 1]
    else:
        pick = [int(v) for v in args.frames.split(",")]
    for k in pick:
        t = times[k]
        view.ViewTime = t
        if lut is not None and args.color == "velocity":
            lut.RescaleTransferFunction(0.0, 1.5)
        elif disp is not None:
            disp.RescaleTransferFunctionToDataRange(False, True)
        path = os.path.join(out, "frame_%04d.png" % k)
        pv.SaveScreenshot(path, view, ImageResolution=[w, h])
        print("render.py: %s (t = %.3f s)" % (path, t), flush=True)
    sys.stdout.flush()
    if args.movie_spec:
        ffmpeg, fps, mp4 = args.movie_spec
        # yuv420p and even sizes: what players and browsers decode.
        cmd = [ffmpeg, "-y", "-loglevel", "error", "-framerate", "%g" % fps, "-i",
               os.path.join(out, "frame_%04d.png"), "-vf", "scale=trunc(iw/2)*2:trunc(ih/2)*2",
               "-c:v", "libx264", "-pix_fmt", "yuv420p", mp4]
        r = subprocess.run(cmd)
        if r.returncode != 0:
            print("render.py: ffmpeg failed (%d): %s" % (r.returncode, " ".join(cmd)),
                  file=sys.stderr, flush=True)
            os._exit(1)
        print("render.py: %s (%d frames at %g fps)" % (mp4, len(pick), fps), flush=True)


main()
