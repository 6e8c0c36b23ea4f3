"""Checks that ParaView loads ferro polyline and image files. Run with pvbatch:

    xvfb-run -a -s "-screen 0 1280x720x24 -noreset" pvbatch tests/cli/pv_load_lines.py FILE... \
        [--lines N] [--line-lengths a,b,...] [--points N] [--line-arrays a,b,...] \
        [--dims X,Y,Z] [--image-arrays a,b,...] [--coords-array NAME] [--png-dir DIR]

(-noreset: see pv_load.py.)

Each FILE is a .vtp, .vtu, .vti or .pvd. It is opened with paraview.simple.OpenDataFile and
checked by the kind of data ParaView reports:
  * poly data / unstructured grid (polylines): --lines is the number of cells, all of them lines
    (vtp: Lines and no Verts; vtu: VTK_POLY_LINE cells), --line-lengths the number of points of
    each line in order (implies --lines and --points), --points the number of points,
    --line-arrays the point arrays it must have;
  * image data: --dims the number of points per axis (from the extent), --image-arrays the
    point arrays it must have; --coords-array names a
    3-component point array that must hold each point's coordinates (so the writer's x-fastest
    layout, origin and spacing agree with ParaView's), to float precision.
A .pvd is checked at its first and last time step (counts, dims and arrays only). One image per file is rendered offscreen to
DIR/<file name>.png (default: next to FILE). Exits nonzero on any failure, printing why.
"""

import argparse
import os
import sys
import traceback


def fail(msg):
    print("pv_load_lines: FAIL: " + msg, flush=True)
    sys.stderr.flush()
    os._exit(1)  # skip ParaView's teardown: exit code 1 whatever state it is in


def int_list(text, what):
    try:
        return [int(v) for v in text.split(",") if v != ""]
    except ValueError:
        fail("bad %s '%s'" % (what, text))


def is_image(info):
    from vtkmodules.vtkCommonDataModel import vtkDataObjectTypes

    name = vtkDataObjectTypes.GetClassNameFromTypeId(info.GetDataSetType())
    return name in ("vtkImageData", "vtkUniformGrid", "vtkStructuredPoints")


def check_summary(reader, where, args):
    """Checks from ParaView's data information (works at any time step). Returns is_image."""
    info = reader.GetDataInformation().DataInformation
    n = info.GetNumberOfPoints()
    cells = info.GetNumberOfCells()
    have = list(reader.PointData.keys())
    image = is_image(info)
    missing = [a for a in (args.image_arrays if image else args.line_arrays) if a not in have]
    if missing:
        fail("%s: point arrays %s missing (have %s)" % (where, missing, have))
    if image:
        ext = info.GetExtent()
        dims = [ext[2 * k + 1] - ext[2 * k] + 1 for k in range(3)]
        if args.dims and dims != args.dims:
            fail("%s: image dims %s, expected %s" % (where, dims, args.dims))
        if n != dims[0] * dims[1] * dims[2]:
            fail("%s: %d points for dims %s" % (where, n, dims))
        print("pv_load_lines: %s: image data, dims %s, %d points, point arrays %s"
              % (where, dims, n, have), flush=True)
    else:
        if args.lines is not None and cells != args.lines:
            fail("%s: %d cells, expected %d lines" % (where, cells, args.lines))
        if args.points is not None and n != args.points:
            fail("%s: %d points, expected %d" % (where, n, args.points))
        print("pv_load_lines: %s: %s, %d cells, %d points, point arrays %s"
              % (where, info.GetDataClassName(), cells, n, have), flush=True)
    return image


def leaf(data):
    """The first non-composite data set in data (Fetch may hand back a multiblock)."""
    if data is not None and data.IsA("vtkCompositeDataSet"):
        it = data.NewIterator()
        it.InitTraversal()
        return None if it.IsDoneWithTraversal() else it.GetCurrentDataObject()
    return data


def check_lines(data, where, args):
    from vtkmodules.vtkCommonCore import vtkIdList

    ids = vtkIdList()
    lengths = []
    if data.IsA("vtkPolyData"):
        if data.GetNumberOfVerts() or data.GetNumberOfPolys() or data.GetNumberOfStrips():
            fail("%s: verts %d, polys %d, strips %d: expected lines only"
                 % (where, data.GetNumberOfVerts(), data.GetNumberOfPolys(),
                    data.GetNumberOfStrips()))
        lines = data.GetLines()
        for c in range(lines.GetNumberOfCells()):
            lines.GetCellAtId(c, ids)
            lengths.append(ids.GetNumberOfIds())
    elif data.IsA("vtkUnstructuredGrid"):
        VTK_POLY_LINE = 4
        for c in range(data.GetNumberOfCells()):
            if data.GetCellType(c) != VTK_POLY_LINE:
                fail("%s: cell %d has type %d, expected VTK_POLY_LINE"
                     % (where, c, data.GetCellType(c)))
            data.GetCellPoints(c, ids)
            lengths.append(ids.GetNumberOfIds())
    else:
        fail("%s: %s is neither poly data nor an unstructured grid" % (where, data.GetClassName()))
    if args.lines is not None and len(lengths) != args.lines:
        fail("%s: %d lines, expected %d" % (where, len(lengths), args.lines))
    if args.line_lengths and lengths != args.line_lengths:
        fail("%s: line lengths %s, expected %s" % (where, lengths, args.line_lengths))
    print("pv_load_lines: %s: %d lines of %s points" % (where, len(lengths), lengths), flush=True)


def check_coords(data, where, name):
    arr = data.GetPointData().GetArray(name)
    if arr is None or arr.GetNumberOfComponents() != 3:
        fail("%s: no 3-component point array '%s'" % (where, name))
    worst = 0.0
    for i in range(data.GetNumberOfPoints()):
        p = data.GetPoint(i)
        a = arr.GetTuple3(i)
        for k in range(3):
            err = abs(a[k] - p[k])
            if err > 1e-6 * max(1.0, abs(p[k])):
                fail("%s: point %d is at %s but '%s' says %s" % (where, i, p, name, a))
            worst = max(worst, err)
    print("pv_load_lines: %s: '%s' matches the point coordinates (max error %g)"
          % (where, name, worst), flush=True)


def load(pv, path, args):
    from paraview import servermanager

    reader = pv.OpenDataFile(path)
    if reader is None:
        fail("%s: ParaView found no reader" % path)
    print("pv_load_lines: %s opened with %s" % (path, reader.GetXMLName()), flush=True)
    times = list(getattr(reader, "TimestepValues", None) or [])
    if path.endswith(".pvd"):
        if not times:
            fail("%s: no time steps" % path)
        for t in (times[0], times[-1]):
            reader.UpdatePipeline(t)
            image = check_summary(reader, "%s at t=%g" % (path, t), args)
    else:
        reader.UpdatePipeline()
        image = check_summary(reader, path, args)
        data = leaf(servermanager.Fetch(reader))
        if data is None:
            fail("%s: fetched no data" % path)
        if image:
            if args.coords_array:
                check_coords(data, path, args.coords_array)
        else:
            check_lines(data, path, args)

    view = pv.CreateView("RenderView")
    view.ViewSize = [640, 480]
    view.OrientationAxesVisibility = 0
    if times:
        view.ViewTime = times[-1]
    disp = pv.Show(reader, view)
    disp.SetRepresentationType("Surface")
    have = list(reader.PointData.keys())
    color = ((args.image_arrays if image else args.line_arrays) or have or [None])[0]
    if color:
        pv.ColorBy(disp, ("POINTS", color))
        disp.RescaleTransferFunctionToDataRange(True, False)
    view.ResetCamera()
    pv.Render(view)
    png_dir = args.png_dir or os.path.dirname(path)
    png = os.path.join(png_dir, os.path.basename(path) + ".png")
    if os.path.exists(png):
        os.remove(png)
    pv.SaveScreenshot(png, view, ImageResolution=[640, 480])
    if not os.path.isfile(png) or os.path.getsize(png) == 0:
        fail("%s: no image written" % png)
    print("pv_load_lines: rendered %s (%d bytes)" % (png, os.path.getsize(png)), flush=True)
    pv.Delete(disp)
    pv.Delete(view)
    pv.Delete(reader)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--lines", type=int, default=None, help="number of polylines")
    ap.add_argument("--line-lengths", default="", help="points per polyline, comma-separated")
    ap.add_argument("--points", type=int, default=None, help="number of points of line files")
    ap.add_argument("--dims", default="", help="image points per axis: X,Y,Z")
    ap.add_argument("--line-arrays", default="", help="point arrays line files must have")
    ap.add_argument("--image-arrays", default="", help="point arrays image files must have")
    ap.add_argument("--coords-array", default="", help="image array holding point coordinates")
    ap.add_argument("--png-dir", default=None, help="directory for the images")
    args = ap.parse_args()
    args.line_arrays = [a for a in args.line_arrays.split(",") if a]
    args.image_arrays = [a for a in args.image_arrays.split(",") if a]
    args.line_lengths = int_list(args.line_lengths, "--line-lengths")
    args.dims = int_list(args.dims, "--dims")
    if args.dims and len(args.dims) != 3:
        fail("--dims takes 3 numbers")
    if args.line_lengths:
        if args.lines is not None and args.lines != len(args.line_lengths):
            fail("--lines %d disagrees with --line-lengths" % args.lines)
        args.lines = len(args.line_lengths)
        if args.points is None:
            args.points = sum(args.line_lengths)
    paths = [os.path.abspath(f) for f in args.files]
    for path in paths:
        if not os.path.isfile(path):
            fail("%s: no such file" % path)

    from paraview import simple as pv

    for path in paths:
        load(pv, path, args)
    print("pv_load_lines: OK, %d files" % len(paths), flush=True)


if __name__ == "__main__":
    try:
        main()
    except SystemExit as e:
        if e.code not in (None, 0):  # argparse errors
            fail("bad arguments")
    except BaseException:
        traceback.print_exc()
        fail("exception")
    # Success: fall off the end (sys.exit() here upsets pvbatch's teardown; see pv_load.py).
