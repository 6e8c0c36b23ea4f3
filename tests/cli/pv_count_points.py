# pvpython tests/cli/pv_count_points.py SERIES.pvd N [ARRAY ...]: the series' last frame, as
# ParaView reads it (a .pvtu of rank pieces included), holds N points and the named arrays.
import sys

from paraview.simple import OpenDataFile, UpdatePipeline, servermanager

src = OpenDataFile(sys.argv[1])
times = list(getattr(src, "TimestepValues", []) or [0.0])
UpdatePipeline(time=times[-1], proxy=src)
data = servermanager.Fetch(src)
if data.IsA("vtkMultiBlockDataSet"):
    data = data.GetBlock(0)
n = data.GetNumberOfPoints()
missing = [a for a in sys.argv[3:] if data.GetPointData().GetArray(a) is None]
print(f"pv_count_points: {sys.argv[1]}: {n} points at t = {times[-1]}, {len(times)} frames")
if n != int(sys.argv[2]) or missing:
    print(f"pv_count_points: FAIL: want {sys.argv[2]} points; missing arrays {missing}")
    sys.exit(1)
