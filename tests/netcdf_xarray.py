#!/usr/bin/env python3
"""The netCDF outputs of `seaice run` read back with xarray (netCDF4 and scipy engines), against
the run's CSV outputs: every value equal, CF metadata present, no NaN stored (fill values).

Run by .ci/run after `cargo test --release` (needs `pip install xarray netCDF4 scipy pandas`):
    python3 tests/netcdf_xarray.py
Prints `netcdf: N passed, M failed` and exits non-zero on a failure.
"""
import math
import os
import subprocess
import sys
import tempfile

import numpy as np
import pandas as pd
import xarray as xr

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = []


def check(name, ok, detail=""):
    RESULTS.append(ok)
    print(f"{'ok  ' if ok else 'FAIL'} {name}{'' if ok else ': ' + detail}")


def same(a, b):
    """Arrays equal value for value, NaN where the other is NaN."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.all((a == b) | (np.isnan(a) & np.isnan(b))))


def run(out):
    # calc 2 on 2.5 km cells for one day: leads open (cracked points), snapshots at 0, 12 h, 1 d
    cmd = [
        "cargo", "run", "--release", "--quiet", "--", "run", "mpm/schulkes-calc2.toml",
        "--quiet", "--out", out,
        "--set", "grid.cell=2500", "--set", "time.end=86400",
        "--set", "output.times=[0.0, 43200.0, 86400.0]",
        "--set", "output.netcdf=true", "--set", "output.figures=false",
        "--set", 'time.start="2021-03-01 06:00:00"',
    ]
    subprocess.run(cmd, cwd=ROOT, check=True)


def main():
    out = tempfile.mkdtemp(prefix="seaice-xarray-")
    run(out)
    tags = ["t0000000000s", "t0000043200s", "t0000086400s"]
    for engine in ["netcdf4", "scipy"]:
        f = xr.open_dataset(os.path.join(out, "fields.nc"), engine=engine)
        p = xr.open_dataset(os.path.join(out, "particles.nc"), engine=engine)
        start = np.datetime64("2021-03-01T06:00:00")
        check(f"{engine}: time decoded from seconds since time.start",
              same((f.time.values - start) / np.timedelta64(1, "s"), [0, 43200, 86400])
              and same((p.time.values - start) / np.timedelta64(1, "s"), [0, 43200, 86400]))
        for ds, what in [(f, "fields"), (p, "particles")]:
            ok = ds.attrs.get("scene") == "schulkes-calc2" and "seaice_version" in ds.attrs \
                and ds.attrs.get("Conventions", "").startswith("CF-")
            check(f"{engine}: {what}.nc global attributes name the scene and the version", ok,
                  str(ds.attrs))
            missing = [v for v in list(ds.data_vars) + list(ds.coords)
                       if v not in ("trajectory",) and not ({"units", "long_name"} <= set(ds[v].attrs) | set(ds[v].encoding))
                       and v != "time"]
            check(f"{engine}: every {what} variable has units and long_name", not missing, str(missing))
        std = {"u": "sea_ice_x_velocity", "v": "sea_ice_y_velocity", "h": "sea_ice_thickness",
               "A": "sea_ice_area_fraction"}
        check(f"{engine}: CF standard names",
              all(f[k].attrs.get("standard_name") == s and p[k].attrs.get("standard_name") == s
                  for k, s in std.items()))
        check(f"{engine}: particles.nc is a trajectory DSG",
              p.attrs.get("featureType") == "trajectory"
              and p.trajectory.attrs.get("cf_role") == "trajectory_id")
        for k, tag in enumerate(tags):
            g = pd.read_csv(os.path.join(out, f"fields_{tag}.csv"))
            nx, ny = f.sizes["x"], f.sizes["y"]
            ok = len(g) == nx * ny and same(g.x.values[:nx], f.x.values) \
                and same(g.y.values[::nx], f.y.values)
            for col in ["u", "v", "h", "A", "div", "shear"]:
                ok = ok and same(g[col].values.reshape(ny, nx), f[col].isel(time=k).values)
            check(f"{engine}: fields.nc at {tag} equals fields_{tag}.csv", ok)
            q = pd.read_csv(os.path.join(out, f"particles_{tag}.csv")).set_index("id")
            ids = q.index.values.astype(int)
            pk = p.isel(time=k)
            ok = True
            for nc_name, csv_name in [("x", "x"), ("y", "y"), ("u", "vx"), ("v", "vy"),
                                      ("sxx", "sxx"), ("syy", "syy"), ("sxy", "sxy"),
                                      ("mass", "mass"), ("area", "area"), ("h", "thickness"),
                                      ("A", "compactness"), ("n_cracks", "n_cracks")]:
                if not same(pk[nc_name].values[ids], q[csv_name].values):
                    ok = False
                    print("   differs:", nc_name)
            n = q.n_cracks.values
            for c in range(pk.sizes["crack"]):
                for nc_name, csv_name in [("crack_angle", f"crack{c+1}_angle_deg"),
                                          ("crack_un", f"crack{c+1}_un"),
                                          ("crack_ut", f"crack{c+1}_ut")]:
                    v = pk[nc_name].values[ids, c]
                    # a crack the point does not have: fill in netCDF, 0 in the CSV
                    want = np.where(n > c, q[csv_name].values, np.nan)
                    if not same(v, want):
                        ok = False
                        print("   differs:", nc_name, c)
            check(f"{engine}: particles.nc at {tag} equals particles_{tag}.csv "
                  f"({int((n > 0).sum())} cracked points)", ok)
            # the gridded thickness is the area-weighted mean of the points in each cell
            dx = float(f.x.values[1] - f.x.values[0])
            x0 = float(f.x.values[0]) - dx / 2
            y0 = float(f.y.values[0]) - dx / 2
            i = np.clip(np.floor((q.x.values - x0) / dx).astype(int), 0, nx - 1)
            j = np.clip(np.floor((q.y.values - y0) / dx).astype(int), 0, ny - 1)
            a = np.zeros((ny, nx))
            ah = np.zeros((ny, nx))
            np.add.at(a, (j, i), q.area.values)
            np.add.at(ah, (j, i), q.area.values * q.thickness.values)
            with np.errstate(invalid="ignore", divide="ignore"):
                h = np.where(a > 0, ah / a, np.nan)
            got = f.h.isel(time=k).values
            err = np.nanmax(np.abs(got - h)) if np.any(a > 0) else 0.0
            check(f"{engine}: fields.nc h at {tag} is the area-weighted mean of the points",
                  same(np.isnan(got), np.isnan(h)) and err <= 1e-12 * np.nanmax(h), f"{err}")
        f.close()
        p.close()
    raw = xr.open_dataset(os.path.join(out, "fields.nc"), mask_and_scale=False)
    check("no NaN stored: undefined cells hold _FillValue",
          all(not np.isnan(raw[v].values).any() for v in raw.data_vars)
          and np.any(raw.h.values == raw.h.attrs["_FillValue"]))
    raw.close()
    passed = sum(RESULTS)
    failed = len(RESULTS) - passed
    print(f"netcdf: {passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
