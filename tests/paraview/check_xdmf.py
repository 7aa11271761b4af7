"""ParaView's own XDMF readers on a run's frames.xdmf, its newest checkpoint's XDMF and a replay's
trace.xdmf, checked against the HDF5 files they point into (docs/files.md).

usage: pvpython check_xdmf.py KICKSCOPE WORK_DIR   (run.sh: skipped where ParaView or h5py is missing)

It runs the README tour's kicking run (to 2.6 s) into WORK_DIR/run and replays its first kick with a short
trace, then checks for each file the time steps the reader offers (count and values) and, at every time
step, each point set's number of points and its arrays (names and components), and at the last time step
the positions and one field value for value. frames.xdmf and the checkpoints are read with Xdmf3ReaderS;
trace.xdmf, whose fields are hyperslabs of [step][item] datasets, with the XDMF Reader (ParaView 5.11's
Xdmf3 readers do not read hyperslabs). Prints the figures it checked; exits 1 at the first mismatch."""
import json
import pathlib
import re
import shutil
import subprocess
import sys
import time as clock

import h5py
import numpy
from paraview import servermanager, simple
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkCompositeDataSet

STAGES = ["after_p2g", "after_grid_update", "after_g2p", "end_of_step"]  # trace.h: a stage's time fraction


def fail(message):
    print("MISMATCH: " + message)
    sys.exit(1)


def expect(what, found, expected):
    if found != expected:
        fail(f"{what}: ParaView reads {found!r}, the HDF5 file holds {expected!r}")


def times_of(reader):
    reader.UpdatePipelineInformation()
    values = reader.TimestepValues  # a float when the file has one time step
    return [values] if isinstance(values, float) else list(values or [])


def point_sets(reader, time):
    """{name: vtk dataset} of the reader's output at `time` (one unnamed set when it is not composite)."""
    reader.UpdatePipeline(time)
    data = servermanager.Fetch(reader)
    if not data.IsA("vtkCompositeDataSet"):
        return {"": data}
    found = {}
    iterator = data.NewIterator()
    iterator.InitTraversal()
    while not iterator.IsDoneWithTraversal():
        meta = iterator.GetCurrentMetaData()
        # the XDMF Reader names a block "particles[1]" when it read one of that name before
        found[re.sub(r"\[\d+\]$", "", meta.Get(vtkCompositeDataSet.NAME()))] = iterator.GetCurrentDataObject()
        iterator.GoToNextItem()
    return found


def arrays_of(data):
    arrays = data.GetPointData()
    return {arrays.GetArrayName(k): arrays.GetArray(k).GetNumberOfComponents() for k in range(arrays.GetNumberOfArrays())}


def components(dataset):
    return 1 if dataset.ndim == 1 else dataset.shape[-1]


def points_of(data, dimension):
    return vtk_to_numpy(data.GetPoints().GetData())[:, :dimension]


def check_frames(path):
    h5 = h5py.File(path.with_suffix(".h5"), "r")
    frames = [h5["frames"][name] for name in sorted(h5["frames"])]
    reader = simple.Xdmf3ReaderS(FileName=[str(path)])
    times = times_of(reader)
    expect(f"{path.name}: time steps", len(times), len(frames))
    expect(f"{path.name}: times", times, [frame.attrs["time"] for frame in frames])
    for time, frame in zip(times, frames):
        sets = point_sets(reader, time)
        expect(f"{path.name} at t = {time}: point sets", len(sets), 1)
        data = next(iter(sets.values()))
        expect(f"{path.name} at t = {time}: points", data.GetNumberOfPoints(), frame["position"].shape[0])
        expect(f"{path.name} at t = {time}: arrays", arrays_of(data),
               {name: components(frame[name]) for name in frame if name != "position"})
    last = frames[-1]
    dimension = last["position"].shape[1]
    expect(f"{path.name}: the last frame's positions", bool(numpy.array_equal(points_of(data, dimension), last["position"][()])), True)
    expect(f"{path.name}: the last frame's J", bool(numpy.array_equal(vtk_to_numpy(data.GetPointData().GetArray("J")), last["J"][()])), True)
    simple.Delete(reader)
    arrays = ", ".join(f"{name} ({count})" for name, count in arrays_of(data).items())
    print(f"{path.name}: {len(times)} time steps, {data.GetNumberOfPoints()} points, arrays {arrays}")


def check_checkpoint(path):
    h5 = h5py.File(path.with_suffix(".h5"), "r")
    particles = h5["particles"]
    reader = simple.Xdmf3ReaderS(FileName=[str(path)])
    times = times_of(reader)
    expect(f"{path.name}: times", times, [h5.attrs["time"]])
    data = next(iter(point_sets(reader, times[0]).values()))
    expect(f"{path.name}: points", data.GetNumberOfPoints(), particles["position"].shape[0])
    expect(f"{path.name}: arrays", arrays_of(data),
           {name: particles[name].shape[1] for name in particles if name != "position"})
    dimension = particles["position"].shape[1]
    expect(f"{path.name}: positions", bool(numpy.array_equal(points_of(data, dimension), particles["position"][()])), True)
    simple.Delete(reader)
    print(f"{path.name}: 1 time step (t = {times[0]:.6g} s), {data.GetNumberOfPoints()} points, "
          f"{len(arrays_of(data))} arrays")


def check_trace(path):
    h5 = h5py.File(path.with_suffix(".h5"), "r")
    steps = h5["steps"]
    dimension = h5.attrs["dimension"]
    padded = lambda count: 3 if count == 2 else count  # the XDMF Reader pads 2-vectors to 3 components
    particle_stages = [stage for stage in STAGES if stage in h5["particles"]]
    expected_times = [time + dt * (STAGES.index(stage) + 1) / 4 for time, dt in zip(steps["time"], steps["dt"])
                      for stage in particle_stages]
    node_arrays = {"index": padded(dimension)}
    for stage in STAGES:
        if stage in h5["nodes"]:
            node_arrays.update({name: padded(components(h5["nodes"][stage][name][0])) for name in h5["nodes"][stage]})
    reader = simple.XDMFReader(FileNames=[str(path)])
    times = times_of(reader)
    expect(f"{path.name}: time steps", len(times), len(steps["step"]) * len(particle_stages))
    expect(f"{path.name}: times", bool(numpy.allclose(times, expected_times, rtol=1e-12, atol=0)), True)
    for k, time in enumerate(times):
        stage = h5["particles"][particle_stages[k % len(particle_stages)]]
        sets = point_sets(reader, time)
        where = f"{path.name} at t = {time} ({particle_stages[k % len(particle_stages)]})"
        expect(f"{where}: point sets", sorted(sets), ["nodes", "particles"])
        expect(f"{where}: particles", sets["particles"].GetNumberOfPoints(), h5["particles"]["id"].shape[0])
        expect(f"{where}: particle arrays", arrays_of(sets["particles"]),
               {"id": 1, **{name: padded(components(stage[name][0])) for name in stage if name != "position"}})
        expect(f"{where}: nodes", sets["nodes"].GetNumberOfPoints(), h5["nodes"]["position"].shape[0])
        expect(f"{where}: node arrays", arrays_of(sets["nodes"]), node_arrays)
    last = h5["particles"][particle_stages[-1]]
    expect(f"{path.name}: the last step's particle positions",
           bool(numpy.array_equal(points_of(sets["particles"], dimension), last["position"][-1])), True)
    expect(f"{path.name}: the last step's particle J",
           bool(numpy.array_equal(vtk_to_numpy(sets["particles"].GetPointData().GetArray("J")), last["J"][-1])), True)
    simple.Delete(reader)
    print(f"{path.name}: {len(times)} time steps ({len(steps['step'])} steps x {len(particle_stages)} stages), "
          f"{sets['particles'].GetNumberOfPoints()} particles with {len(arrays_of(sets['particles']))} arrays, "
          f"{sets['nodes'].GetNumberOfPoints()} nodes with {len(node_arrays)} arrays")


def main(kickscope, work):
    shutil.rmtree(work, ignore_errors=True)
    start = clock.monotonic()
    run = work / "run"
    subprocess.run([kickscope, "run", str(pathlib.Path(__file__).parents[2] / "cases" / "dam_break.json"),
                    "--out", str(run), "--threads", "2", "--end-time", "2.6", "--quiet",
                    "--set", "solver.wave_speed=initial_K", "--set", "solver.cfl=0.3"], check=True)
    events = [json.loads(line) for line in (run / "events.jsonl").read_text().splitlines()]
    kick = next(k for k, event in enumerate(events) if event["level"] == "kick")
    subprocess.run([kickscope, "replay", str(run), "--event", str(kick), "--threads", "2", "--trace-steps", "5",
                    "--quiet"], check=True)
    print(f"run and replay: {clock.monotonic() - start:.1f} s")
    for check, path in [(check_frames, run / "frames.xdmf"),
                        (check_checkpoint, sorted((run / "checkpoints").glob("checkpoint-*.xdmf"))[-1]),
                        (check_trace, run / f"replay-event-{kick}" / "trace.xdmf")]:
        start = clock.monotonic()
        check(path)
        print(f"  read and checked in {clock.monotonic() - start:.1f} s")
    shutil.rmtree(work)


if __name__ == "__main__":
    main(sys.argv[1], pathlib.Path(sys.argv[2]))
