"""``python -m dataset_contract.convert``: COCO keypoints and CeDiRNet-MuJoCo converters.

    python -m dataset_contract.convert to-coco ROOT out.json
    python -m dataset_contract.convert from-coco coco.json ROOT      # writes ROOT/annotations.json
    python -m dataset_contract.convert to-cedirnet-mujoco ROOT OUT [--convention vicos] [--copy]
"""

from __future__ import annotations

import argparse
import sys

from dataset_contract.cedirnet_mujoco import CONVENTIONS, export_cedirnet_mujoco
from dataset_contract.coco import DEFAULT_BBOX_SIZE_PX, from_coco, to_coco, write_annotations
from dataset_contract.errors import DatasetError
from dataset_contract.io import atomic_write_json


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dataset_contract.convert", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("to-coco", help="canonical dataset -> COCO keypoints JSON")
    p.add_argument("root")
    p.add_argument("out")
    p.add_argument("--bbox-size", type=float, default=DEFAULT_BBOX_SIZE_PX)
    p = sub.add_parser("from-coco", help="COCO keypoints JSON -> ROOT/annotations.json")
    p.add_argument("coco")
    p.add_argument("root", help="folder the COCO file_names are relative to")
    p = sub.add_parser("to-cedirnet-mujoco", help="canonical dataset -> CeDiRNet-MuJoCo layout")
    p.add_argument("root")
    p.add_argument("out")
    p.add_argument("--convention", choices=CONVENTIONS, default="outward")
    p.add_argument("--copy", action="store_true", help="copy files instead of hard-linking")
    args = parser.parse_args(argv)
    try:
        if args.command == "to-coco":
            coco = to_coco(args.root, bbox_size=args.bbox_size)
            atomic_write_json(args.out, coco, indent=None)
            print(f"{args.out}: {len(coco['images'])} images, {len(coco['annotations'])} corners")
        elif args.command == "from-coco":
            entries = from_coco(args.coco)
            path = write_annotations(args.root, entries)
            print(f"{path}: {len(entries)} images")
        else:
            n = export_cedirnet_mujoco(args.root, args.out, convention=args.convention, link=not args.copy)
            print(f"{args.out}: {n} samples")
    except DatasetError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
