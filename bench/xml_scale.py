"""How ``btc convert`` scales with BehaviorTree.CPP XML: deep and wide trees, both ways.

    python bench/xml_scale.py [--quick] [--baseline DIR]

Each conversion runs ``btc convert`` in a fresh process (so the figures include starting
Python and importing btc) and prints its wall time and peak memory (the child's maxrss).
Issue 13's targets: a 10,000-deep and a 100,000-wide tree convert both ways in < 10 s each,
memory linear (the deep tree is also converted 100,000 deep: no recursion limit); a 1 KB XML
input in < 1 s and < 100 MB.  ``--quick`` uses a tenth of the sizes.  ``--baseline DIR`` runs
every conversion a second time, side by side, with the btc of another source tree (e.g.
``git archive main | tar -x -C /tmp/btc-main``) and prints the ratios; a baseline run that
fails or takes more than 60 s is shown as such.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

_RUN = """
import importlib.util, os, resource, sys
import btc
if len(sys.argv) > 3:  # a source tree: map btc.grammar and btc.stdlib as pyproject.toml does
    for sub in ("grammar", "stdlib"):
        folder = os.path.join(sys.argv[3], sub)
        spec = importlib.util.spec_from_file_location(
            "btc." + sub, os.path.join(folder, "__init__.py"), submodule_search_locations=[folder]
        )
        module = importlib.util.module_from_spec(spec)
        sys.modules["btc." + sub] = module
        spec.loader.exec_module(module)
from btc.convert import convert
convert(sys.argv[1], sys.argv[2])
print(btc.__file__, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def deep_xml(n: int) -> str:
    # alternating Inverter / ReactiveSequence, so both decorators and controls nest
    opens, closes = [], []
    for i in range(n):
        tag = "Inverter" if i % 2 else "ReactiveSequence"
        opens.append(f"<{tag}>")
        closes.append(f"</{tag}>")
    body = "".join(opens) + "<a/>" + "".join(reversed(closes))
    return f'<root BTCPP_format="4"><BehaviorTree ID="main">{body}</BehaviorTree></root>\n'


def wide_xml(n: int) -> str:
    leaves = "".join(f'<a{i % 7} x="{i}"/>' if i % 3 else "<c/>" for i in range(n))
    return (
        '<root BTCPP_format="4"><BehaviorTree ID="main"><Sequence>'
        f"{leaves}</Sequence></BehaviorTree></root>\n"
    )


def small_xml() -> str:
    """About 1 KB: a Nav2-style tree."""
    return """<root BTCPP_format="4" main_tree_to_execute="main">
  <BehaviorTree ID="main">
    <RecoveryNode number_of_retries="6" name="NavigateRecovery">
      <PipelineSequence name="NavigateWithReplanning">
        <RateController hz="1.0">
          <ComputePathToPose goal="{goal}" path="{path}" planner_id="GridBased"/>
        </RateController>
        <FollowPath path="{path}" controller_id="FollowPath"/>
      </PipelineSequence>
      <ReactiveFallback name="RecoveryFallback">
        <GoalUpdated/>
        <Sequence name="RecoveryActions">
          <ClearEntireCostmap service_name="local_costmap/clear_entirely"/>
          <Spin spin_dist="1.57"/>
          <Wait wait_duration="5"/>
        </Sequence>
      </ReactiveFallback>
    </RecoveryNode>
  </BehaviorTree>
  <TreeNodesModel>
    <Control ID="RecoveryNode"><input_port name="number_of_retries" type="int"/></Control>
    <Control ID="PipelineSequence"/>
    <Decorator ID="RateController"><input_port name="hz" type="double"/></Decorator>
    <Action ID="ComputePathToPose">
      <input_port name="goal"/><output_port name="path"/><input_port name="planner_id"/>
    </Action>
    <Action ID="FollowPath"><input_port name="path"/><input_port name="controller_id"/></Action>
    <Condition ID="GoalUpdated"/>
  </TreeNodesModel>
</root>
"""


def run(source: Path, target: Path, btc_dir: str | None = None) -> tuple[float, float] | str:
    """Seconds and peak MB of ``btc convert source -o target`` in a fresh process (with the
    btc of ``btc_dir`` when given: then a failure or a timeout is returned as text)."""
    env = dict(os.environ)
    flags = []
    if btc_dir is not None:
        # -S: no .pth files, so the editable install of this btc cannot shadow the other one;
        # the dependencies (lark) still come from this environment's site-packages
        flags = ["-S"]
        env["PYTHONPATH"] = os.pathsep.join([btc_dir, sysconfig.get_paths()["purelib"]])
    start = time.perf_counter()
    try:
        done = subprocess.run(
            [
                sys.executable,
                *flags,
                "-c",
                _RUN,
                str(source),
                str(target),
                *([btc_dir] * bool(flags)),
            ],
            capture_output=True,
            text=True,
            env=env,
            cwd=source.parent,  # not this source tree ("python -c" puts the cwd on sys.path)
            timeout=60 if btc_dir is not None else None,
        )
    except subprocess.TimeoutExpired:
        return "> 60 s"
    seconds = time.perf_counter() - start
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["?"])[-1][:60]
        if btc_dir is not None:
            return f"failed ({last})"
        raise SystemExit(f"{source.name} -> {target.name} failed:\n{done.stderr[-2000:]}")
    where, rss = done.stdout.split()[-2:]
    expected = Path(btc_dir or Path(__file__).resolve().parents[1]).resolve()
    if not Path(where).resolve().is_relative_to(expected):
        raise SystemExit(f"ran the btc of {where}, not of {expected}")
    return seconds, int(rss) / 1024


def shown(result: tuple[float, float] | str) -> str:
    if isinstance(result, str):
        return f"{result:>18}"
    return f"{result[0]:6.2f} s {result[1]:6.0f} MB"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a tenth of the sizes")
    parser.add_argument("--baseline", metavar="DIR", help="also run the btc of this source tree")
    args = parser.parse_args()
    scale = 10 if args.quick else 1
    cases = [
        ("1 KB Nav2-style XML", small_xml()),
        (f"{10_000 // scale:,}-deep tree", deep_xml(10_000 // scale)),
        (f"{100_000 // scale:,}-deep tree", deep_xml(100_000 // scale)),
        (f"{100_000 // scale:,}-wide tree", wide_xml(100_000 // scale)),
    ]
    print(f"{'input':40} {'xml -> bt':>18} {'bt -> xml':>18}  (seconds, peak MB)")
    with tempfile.TemporaryDirectory() as tmp:
        for name, text in cases:
            xml = Path(tmp) / "in.xml"
            xml.write_text(text, encoding="utf-8")
            bt, back = Path(tmp) / "out.bt", Path(tmp) / "back.xml"
            first = run(xml, bt)
            second = run(bt, back)
            size = os.path.getsize(xml) / 1024
            label = f"{name} ({size:,.0f} KB)"
            print(f"{label:40} {shown(first)}   {shown(second)}")
            if args.baseline:
                # the baseline reads the same inputs (its own .bt output might differ)
                old = [run(xml, Path(tmp) / "old.bt", args.baseline)]
                old.append(run(bt, Path(tmp) / "old.xml", args.baseline))
                ratios = []
                for new, was in zip((first, second), old, strict=True):
                    if isinstance(was, str):
                        ratios.append("")
                    else:
                        ratios.append(f"x{was[0] / new[0]:.1f} time, x{was[1] / new[1]:.1f} MB")
                print(f"{'  baseline':40} {shown(old[0])}   {shown(old[1])}")
                print(f"{'  baseline / this':40} {ratios[0]:>18}   {ratios[1]:>18}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
