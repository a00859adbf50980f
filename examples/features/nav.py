"""The vocabulary ``nav`` of examples/features/ports.bt (docs/language.md, "Blackboard and ports").

btc check examples/features/ports.bt     # examples/features/btc.toml names this vocabulary
python examples/features/nav.py
"""

import btc

vocabulary = btc.Vocabulary("nav")


@vocabulary.action
def find_pose(ctx, thing: str, pose: btc.Output[str]) -> btc.Status:
    pose.set(ctx["poses"][thing])  # BT.CPP's setOutput
    return btc.SUCCESS


@vocabulary.action
def move_to(ctx, place: str) -> btc.Status:  # receives the value of {cup_pose}
    ctx["visited"].append(place)
    return btc.SUCCESS


if __name__ == "__main__":
    tree = btc.compile(open("examples/features/ports.bt").read(), [vocabulary])
    ctx = {"poses": {"cup": "shelf 2"}, "visited": []}
    print(tree.tick(ctx), ctx["visited"], tree.blackboard["cup_pose"])
