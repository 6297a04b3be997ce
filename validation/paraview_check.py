"""Opens a run's ParaView and netCDF outputs with ParaView's own readers and prints what they see.

    pvpython validation/paraview_check.py OUT_DIR        (Debian: apt-get install paraview)

OUT_DIR is a `seaice run` output directory with `output.vtk` (default) and `output.netcdf = true`,
e.g. `seaice run mpm/strait.toml --out OUT_DIR`. Checks, each printed and asserted:
- `particles.pvd` (PVD reader): one time step per snapshot at its time, every column of the particle
  CSV as point data (crack angles and jumps included), `TimeValue` equal to the step's time;
- `fields.pvd`: image data on the grid's cells with the gridded fields as cell data; a Threshold on
  `ice` keeps the cells with ice (those with values in `fields_t...s.csv`);
- `fields.nc` (ParaView's NetCDF CF reader, spherical coordinates off, fill values as NaN): the
  snapshot times, the fields on the cell centres, undefined cells NaN.
"""
import csv
import glob
import math
import os
import sys

from paraview import servermanager as sm
from paraview.simple import NetCDFReader, PVDReader, Threshold

d = sys.argv[1]
snaps = sorted(glob.glob(os.path.join(d, "particles_t*.csv")))
times = [float(os.path.basename(s)[len("particles_t"):-len("s.csv")]) for s in snaps]

p = PVDReader(FileName=os.path.join(d, "particles.pvd"))
p.UpdatePipelineInformation()
assert list(p.TimestepValues) == times, (list(p.TimestepValues), times)
with open(snaps[-1]) as fh:
    header = next(csv.reader(fh))
    rows = sum(1 for _ in fh)
for t in times:
    p.UpdatePipeline(t)
    o = sm.Fetch(p)
    pd = o.GetPointData()
    names = {pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())}
    missing = [c for c in header if c not in names and c not in ("x", "y", "vx", "vy")]
    assert not missing and "velocity" in names, missing
    assert o.GetFieldData().GetArray("TimeValue").GetValue(0) == t
print(f"particles.pvd: {len(times)} steps at {times} s, {o.GetNumberOfPoints()} points "
      f"(CSV {rows}), point data {sorted(names)}")
assert o.GetNumberOfPoints() == rows

f = PVDReader(FileName=os.path.join(d, "fields.pvd"))
f.UpdatePipelineInformation()
assert list(f.TimestepValues) == times
f.UpdatePipeline(times[-1])
img = sm.Fetch(f)
cd = img.GetCellData()
cells = [cd.GetArrayName(i) for i in range(cd.GetNumberOfArrays())]
th = Threshold(Input=f, Scalars=["CELLS", "ice"])
if hasattr(th, "LowerThreshold"):
    th.LowerThreshold, th.UpperThreshold = 0.5, 1.5
else:
    th.ThresholdRange = [0.5, 1.5]
th.UpdatePipeline(times[-1])
ice_cells = sm.Fetch(th).GetNumberOfCells()
with open(os.path.join(d, os.path.basename(snaps[-1]).replace("particles_", "fields_"))) as fh:
    with_ice = sum(1 for r in csv.DictReader(fh) if r["h"] != "")
print(f"fields.pvd: {img.GetClassName()} dims {img.GetDimensions()} origin {img.GetOrigin()} "
      f"spacing {img.GetSpacing()}, cell data {cells}; Threshold on ice: {ice_cells} cells "
      f"(CSV rows with ice {with_ice})")
assert img.GetClassName() == "vtkImageData" and ice_cells == with_ice

n = NetCDFReader(FileName=[os.path.join(d, "fields.nc")])
n.SphericalCoordinates = 0
n.ReplaceFillValueWithNan = 1
n.Dimensions = "(y, x)"
n.UpdatePipelineInformation()
assert [float(t) for t in n.TimestepValues] == times, list(n.TimestepValues)
n.UpdatePipeline(times[-1])
g = sm.Fetch(n)
a = g.GetPointData()
h = a.GetArray("h")
vals = [h.GetValue(i) for i in range(h.GetNumberOfTuples())]
defined = sum(1 for v in vals if not math.isnan(v))
print(f"fields.nc (NetCDF CF reader): {g.GetClassName()} bounds {g.GetBounds()}, arrays "
      f"{sorted(a.GetArrayName(i) for i in range(a.GetNumberOfArrays()))}, h defined in "
      f"{defined} cells (CSV {with_ice})")
assert defined == with_ice
print("paraview: 3 passed, 0 failed")
