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
outline with its floor. The camera frames the container, the liquid and the field lines, or is
the case's [view] (run.json "view"). Writes DIR/frame_NNNN.png (default RUN_DIR/render/).
"""

import argparse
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
        sd.Specular = 0.35
        sd.SpecularPower = 25
        if args.color in ("surface", "particles"):
            sd.ColorArrayName = ["POINTS", ""]
            sd.DiffuseColor = sd.AmbientColor = [0.22, 0.24, 0.30]
        else:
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


def view_of(run):
    """The case's [view] as run.json records it, or None."""
    import json
    try:
        return json.load(open(os.path.join(run, "run.json"))).get("view")
    except (OSError, ValueError):
        return None


def container_bounds(pv, run):
    """The container's box: the wall particles' bounds (boundary.vtu); None without them."""
    for name in ("boundary.vtu", "boundary.vtp"):
        path = os.path.join(run, name)
        if os.path.isfile(path):
            src = pv.OpenDataFile(path)
            src.UpdatePipeline()
            b = list(src.GetDataInformation().GetBounds())
            return b if b[1] > b[0] else None
    return None


def render_frames(pv, view, run, out, parts, times, args, w, h, disp, lut, surface):
    box = container_bounds(pv, run)
    if box is not None:
        # The container: a grey outline, and its floor as a light plane the liquid stands on.
        walls = pv.OpenDataFile(os.path.join(run, "boundary.vtu" if os.path.isfile(
            os.path.join(run, "boundary.vtu")) else "boundary.vtp"))
        wd = pv.Show(pv.Outline(Input=walls), view)
        wd.DiffuseColor = wd.AmbientColor = [0.55, 0.55, 0.55]
        floor = pv.Plane(Origin=[box[0], box[2], box[4]], Point1=[box[1], box[2], box[4]],
                         Point2=[box[0], box[3], box[4]])
        fd = pv.Show(floor, view)
        fd.ColorArrayName = ["POINTS", ""]
        fd.DiffuseColor = fd.AmbientColor = [0.78, 0.78, 0.76]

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

    # z is up in ferro (gravity -z): look from the front-left, slightly above (steeper at a
    # surface, so the spikes show).
    parts.UpdatePipeline(times[0])
    b = parts.GetDataInformation().GetBounds()
    for name in ("boundary.vtu", "boundary.vtp"):
        path = os.path.join(run, name)
        if os.path.isfile(path):
            b = pv.OpenDataFile(path).GetDataInformation().GetBounds()
    c = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2]
    size = max(b[1] - b[0], b[3] - b[2], b[5] - b[4])
    if surface is not None:  # frame the liquid, not the container and magnet bodies
        surface.UpdatePipeline(times[-1])
        b = surface.GetDataInformation().GetBounds()
        c = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2]
        size = max(b[1] - b[0], b[3] - b[2], b[5] - b[4])
    view.CameraFocalPoint = c
    up = 0.8 if surface is not None else 0.9
    view.CameraPosition = [c[0] - 0.5 * size, c[1] + 1.8 * size, c[2] + up * size]
    view.CameraViewUp = [0, 0, 1]
    if surface is None:
        view.ResetCamera()
        view.GetActiveCamera().Zoom(1.25)
    else:  # field lines reach far: frame the liquid and its container
        if box is not None:
            b = [min(b[0], box[0]), max(b[1], box[1]), min(b[2], box[2]), max(b[3], box[3]),
                 min(b[4], box[4]), max(b[5], box[5])]
            c = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2]
            size = max(b[1] - b[0], b[3] - b[2], b[5] - b[4])
        view.CameraFocalPoint = c
        view.CameraPosition = [c[0] - 0.7 * size, c[1] - 2.0 * size, c[2] + 1.5 * size]
    camera = view_of(run)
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
