"""How ``btc convert`` scales with BehaviorTree.CPP XML: deep and wide trees, both ways.

    python bench/xml_scale.py [--quick]

Each conversion runs ``btc convert`` in a fresh process (so the figures include starting
Python and importing btc) and prints its wall time and peak memory (the child's maxrss).
Issue 13's targets: a 10,000-deep and a 100,000-wide tree convert both ways in < 10 s each,
memory linear (the deep tree is also converted 100,000 deep: no recursion limit); a 1 KB XML
input in < 1 s and < 100 MB.  ``--quick`` uses a tenth of the sizes.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_RUN = """
import resource, sys
from btc.convert import convert
convert(sys.argv[1], sys.argv[2])
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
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


def run(source: Path, target: Path) -> tuple[float, float]:
    """Seconds and peak MB of ``btc convert source -o target`` in a fresh process."""
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", _RUN, str(source), str(target)], capture_output=True, text=True
    )
    seconds = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"{source.name} -> {target.name} failed:\n{done.stderr[-2000:]}")
    return seconds, int(done.stdout.split()[-1]) / 1024


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a tenth of the sizes")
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
            s1, m1 = run(xml, bt)
            s2, m2 = run(bt, back)
            size = os.path.getsize(xml) / 1024
            label = f"{name} ({size:,.0f} KB)"
            print(f"{label:40} {s1:6.2f} s {m1:6.0f} MB   {s2:6.2f} s {m2:6.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
