#!/usr/bin/env pvpython
"""Render one snapshot of a run as ParaView shows it (docs/output.md, "ParaView").

    xvfb-run -a pvpython postproc/render_scene.py OUT/snapshots.xmf picture.png [--step N] [--size W,H]

Stones are drawn as their pebbles (spheres of their radius, coloured by the speed of the pebble's
centre), contacts and bonds as lines coloured by their normal force, the box walls as a faint
outline and the sleeper as a translucent surface. Everything comes from snapshots.xmf and the
snapshot files it names: nothing is built by hand. The last snapshot unless --step is given.
Needs ParaView's pvpython (Debian: paraview, python3-paraview) and a display: xvfb-run gives one
(ParaView 5.11 of Debian aborts with --force-offscreen-rendering).
"""
import argparse
import os
import sys

from paraview import servermanager
from paraview.simple import (Clip, ColorBy, CreateView, ExtractBlock, Glyph, GetColorTransferFunction, GetScalarBar,
                             Render, SaveScreenshot, Show, XDMFReader)


def block_names(reader):
    """The non-empty blocks at the reader's current time: bodies, pebbles, contacts, bonds, walls."""
    data = servermanager.Fetch(reader)
    return {data.GetMetaData(i).Get(data.NAME()) for i in range(data.GetNumberOfBlocks())
            if data.GetBlock(i) is not None and data.GetBlock(i).GetNumberOfCells() > 0}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("xmf", help="snapshots.xmf of a run's output folder")
    ap.add_argument("png", help="picture to write")
    ap.add_argument("--step", type=int, help="the snapshot's step (default: the last)")
    ap.add_argument("--size", default="1600,1000", help="picture size W,H in pixels (default 1600,1000)")
    args = ap.parse_args()
    xmf = os.path.abspath(args.xmf)  # the reader resolves the HDF5 files against the xmf's folder
    reader = XDMFReader(FileNames=[xmf])  # ParaView's "XDMF Reader": blocks named by grid
    reader.UpdatePipelineInformation()
    times = list(reader.TimestepValues) if reader.TimestepValues else [0.0]
    time = times[-1]
    if args.step is not None:
        index = open(os.path.join(os.path.dirname(xmf), "snapshots.index")).read().split("\n")
        steps = {int(l.split()[0]): float(l.split()[1]) for l in index if l and not l.startswith("#")}
        if args.step not in steps:
            sys.exit(f"render_scene.py: no snapshot at step {args.step} in {xmf} (steps {sorted(steps)})")
        time = steps[args.step]
    reader.UpdatePipeline(time)
    present = block_names(reader)
    if "pebbles" not in present and "bodies" not in present:
        sys.exit(f"render_scene.py: {xmf} has no bodies at t = {time}")
    width, height = (int(v) for v in args.size.split(","))
    view = CreateView("RenderView")
    view.ViewSize = [width, height]
    view.ViewTime = time
    view.UseColorPaletteForBackground = 0
    view.Background = [1, 1, 1]
    view.OrientationAxesVisibility = 0
    def block(name):
        return ExtractBlock(Input=reader, Selectors=[f"/Root/{name}"])

    # Stones as their pebbles (spheres as bodies in a scene of spheres), the front half cut away
    # (whole pebbles: a crinkle clip at the domain's mid-plane in y) so the contacts inside show.
    balls = "pebbles" if "pebbles" in present else "bodies"
    source = block(balls)
    source.UpdatePipeline(time)
    bounds = source.GetDataInformation().GetBounds()
    cut = Clip(Input=source, ClipType="Plane", Crinkleclip=1)
    cut.ClipType.Origin = [0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3]), 0.5 * (bounds[4] + bounds[5])]
    cut.ClipType.Normal = [0, -1, 0]
    cut.Invert = 1  # keep the far half (y above the mid-plane)
    pebbles = Glyph(Input=cut, GlyphType="Sphere")
    pebbles.ScaleArray = ["POINTS", "radius"]
    pebbles.ScaleFactor = 2.0  # the sphere source has diameter 1
    pebbles.GlyphMode = "All Points"
    pebbles.GlyphType.ThetaResolution = 16
    pebbles.GlyphType.PhiResolution = 12
    shown = Show(pebbles, view)
    ColorBy(shown, ("POINTS", "velocity", "Magnitude"))
    speed = GetColorTransferFunction("velocity")
    speed.ApplyPreset("Viridis (matplotlib)", True)
    # Speeds too span orders of magnitude (a bed at rest, a few stones moving).
    pebbles.UpdatePipeline(time)
    vmax = pebbles.GetPointDataInformation().GetArray("velocity").GetRange(-1)[1]
    speed.MapControlPointsToLogSpace()
    speed.UseLogScale = 1
    speed.RescaleTransferFunction(max(vmax * 1e-4, 1e-12), max(vmax, 2e-12))
    bar = GetScalarBar(speed, view)
    bar.Title = "speed [m/s]"
    bar.ComponentTitle = ""
    bar.TitleColor = bar.LabelColor = [0, 0, 0]
    shown.SetScalarBarVisibility(view, True)
    if "bonds" in present:  # glue bonds: thin grey lines
        bonds = Show(block("bonds"), view)
        bonds.ColorArrayName = ["CELLS", ""]
        bonds.DiffuseColor = bonds.AmbientColor = [0.45, 0.45, 0.5]
        bonds.LineWidth = 1.0
    for name in ("contacts",):
        if name not in present:  # no contacts yet
            continue
        lines = Show(block(name), view)
        ColorBy(lines, ("CELLS", "normal_force"))
        force = GetColorTransferFunction("normal_force")
        force.ApplyPreset("Inferno (matplotlib)", True)
        # Forces span orders of magnitude: a log scale from 1 N to the largest.
        block(name).UpdatePipeline(time)
        top = max(2.0, block(name).GetCellDataInformation().GetArray("normal_force").GetRange(0)[1])
        force.MapControlPointsToLogSpace()
        force.UseLogScale = 1
        force.RescaleTransferFunction(1.0, top)
        lines.LineWidth = 4.0
        lines.RenderLinesAsTubes = 1
        fbar = GetScalarBar(force, view)
        fbar.Title = "normal force [N]"
        fbar.ComponentTitle = ""
        fbar.TitleColor = fbar.LabelColor = [0, 0, 0]
        fbar.WindowLocation = "Upper Left Corner"
        lines.SetScalarBarVisibility(view, True)
    walls = Show(block("walls"), view)
    walls.Representation = "Surface With Edges"
    walls.ColorArrayName = ["CELLS", ""]
    walls.DiffuseColor = [0.55, 0.55, 0.6]
    walls.EdgeColor = [0.3, 0.3, 0.3]
    walls.Opacity = 0.15
    # Framed on the bed (not on the domain's headroom), from the front left and above.
    centre = [0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3]), 0.5 * (bounds[4] + bounds[5])]
    size = max(bounds[1] - bounds[0], bounds[3] - bounds[2], bounds[5] - bounds[4])
    view.CameraFocalPoint = centre
    view.CameraPosition = [centre[0] - 0.75 * size, centre[1] - 1.5 * size, centre[2] + 0.8 * size]
    view.CameraViewUp = [0, 0, 1]
    view.CameraViewAngle = 30
    Render(view)
    SaveScreenshot(args.png, view, ImageResolution=[width, height])
    print(f"render_scene.py: {args.png} ({width}x{height}) from {xmf} at t = {time:.6g} s")


if __name__ == "__main__":
    main()
