"""Command line of ``scripts/evaluate_reid``: the paper's Re-ID scene protocol on labelled images.

See :mod:`followme.tools.reid_eval` for the layouts, the protocol and the metrics. Prints a table
(or, with ``--json``, one JSON object) and with ``--output-dir`` writes ``results.json`` and the
confusion-matrix PNG(s).
"""
import argparse
import json
import logging
import os
import time
from typing import Dict, Optional, Sequence, Tuple

import numpy as np

from followme.core.perception import defaults
from followme.core.perception.reid import make_extractor
from followme.core.target.metric import metric_params_checked
from followme.core.target.model import minimum_samples
from followme.tools import reid_data, reid_eval
from followme.tools.cli_args import key_value

log = logging.getLogger(__name__)

EPILOG = """\
layouts of DATA (--layout auto picks market when every file name is a Market-1501 name):
  folders   DATA/<identity>/<any sub-folders>/*.jpg|*.png ; camera = the first sub-folder
            under the identity (e.g. DATA/alice/cam1/0001.png is alice seen by cam1)
  market    Market-1501 names anywhere under DATA: 0001_c1s1_000151_01.jpg = identity 0001,
            camera c1; identities -1 and 0000 (junk) are skipped
  cameras   DATA/<camera>/<identity>.png
  prid      PRID 2011 single-shot: cam_a|cam_b/person_NNNN.png, persons 1-200 in both cameras,
            the others different people in each
  viper     VIPeR's IIIICCCC.png (identity IIII, camera CCCC = 0001 or 0002)
  --views N single-shot data: each image of the calibration camera (--camera-split) also gives
            N - 1 jittered copies (mirrored, corners cut), so a calibration has N views of one image
  --masks M a parallel folder: for DATA/<rel>/x.jpg the mask is M/<rel>/x.png, same size,
            nonzero = person; pixels outside the mask are set to 0
  --from-mot DIR instead of DATA: a MOTChallenge sequence (or a folder of them), ground-truth
            pedestrians (class 1, active, visibility >= --min-visibility) cropped in memory;
            identity = <sequence>/<id>, camera = sequence, time = frame (nothing is written)
time order (--drift) = relative path (folders), file name (market), frame (MOT).

examples:
  evaluate_reid DATA --camera-split cam1:cam2 --output-dir out/
  evaluate_reid --from-mot $FOLLOWME_DATA/mot17-mini --calibration-images 5 --distractors 5 --json
  evaluate_reid --from-mot $FOLLOWME_DATA/mot17-mini --drift --adapt --metric paper \\
      --adapt-param discriminative=False
  evaluate_reid $FOLLOWME_DATA/viper/VIPeR_m --layout viper --camera-split 0001:0002 \\
      --views 6 --calibration-images 6 --extractor openvino --metric cosine
"""


def _camera_pair(text: str) -> Tuple[str, str]:
    calibration, sep, test = text.partition(":")
    if not sep or not calibration or not test:
        raise argparse.ArgumentTypeError(f"--camera-split wants CALIBRATION:TEST, got {text!r}")
    return calibration, test


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser (documents both layouts in --help)."""
    parser = argparse.ArgumentParser(
        prog="evaluate_reid", formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG,
        description="Re-ID evaluation with the FollowMe scene protocol (target among K "
                    "distractors / distractors only), rank-1 / mAP, and a drift protocol with "
                    "online adaptation.")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("data", nargs="?", help="folder of labelled person images (layouts below)")
    source.add_argument("--from-mot", metavar="DIR",
                        help="MOTChallenge sequence(s) instead of DATA")
    parser.add_argument("--layout",
                        choices=("auto", "folders", "market", "cameras", "prid", "viper"),
                        default="auto")
    parser.add_argument("--views", type=int, default=1, metavar="N",
                        help="with --camera-split: N views (the image + N-1 jittered) per "
                             "calibration image")
    parser.add_argument("--masks", metavar="DIR",
                        help="parallel folder of PNG masks (nonzero = person)")
    parser.add_argument("--min-visibility", type=float, default=0.5,
                        help="MOT visibility cutoff (0.5)")
    parser.add_argument("--extractor", default=defaults.EXTRACTOR,
                        help=f"Re-ID backend ({defaults.EXTRACTOR}, perception's default)")
    parser.add_argument("--param", type=key_value, action="append", default=[], metavar="KEY=VALUE",
                        help="extractor constructor argument, repeatable (e.g. weights=model.onnx)")
    parser.add_argument("--batch-size", type=int, default=32)
    parser.add_argument("--calibration-images", type=int, default=5, metavar="N",
                        help="calibration images per target (5; the smallest the 2/3 : 1/3 split "
                             "allows)")
    parser.add_argument("--split", type=float, default=2.0 / 3.0,
                        help="mu/sigma share of calibration (2/3)")
    parser.add_argument("--k", type=float, default=2.0, help="lambda = mu_d + k sigma_d (2)")
    parser.add_argument("--metric", choices=("paper", "cosine"), default=defaults.METRIC,
                        help="the scene protocol's target metric (followme.core.target.metric; "
                             f"{defaults.METRIC}, perception's default)")
    parser.add_argument("--metric-param", type=key_value, action="append", default=[],
                        metavar="KEY=VALUE",
                        help="metric parameter, repeatable (cosine: spread=0.7, margin=0.7)")
    parser.add_argument("--distractors", type=int, default=5, metavar="K",
                        help="distractors per scene (5)")
    parser.add_argument("--scenes", type=int, default=20,
                        help="target scenes and no-target scenes per identity (20 of each)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--camera-split", type=_camera_pair, metavar="CAL:TEST",
                        help="calibrate on camera / sub-folder CAL, test (and draw distractors) "
                             "on TEST")
    parser.add_argument("--drift", action="store_true",
                        help="calibrate on each identity's first images in time order, test on "
                             "the rest in order, distractors from a fixed group of 2K companions")
    parser.add_argument("--adapt", action="store_true",
                        help="also run the online AdaptiveIdentifier "
                             "(followme.core.target.adaptation)")
    parser.add_argument("--adapt-param", type=key_value, action="append", default=[],
                        metavar="KEY=VALUE",
                        help="AdaptiveIdentifier argument, repeatable (e.g. discriminative=False, "
                             "damping=0.1)")
    parser.add_argument("--json", action="store_true", help="print only the JSON result")
    parser.add_argument("--output-dir", metavar="DIR",
                        help="write results.json and confusion PNGs here")
    return parser


def _table(name: str, result: Dict) -> str:
    t, n = result["target"], result["no_target"]
    return (f"{name:<10} acc {result['accuracy']:.3f} | target P {t['precision']:.3f} "
            f"R {t['recall']:.3f} F1 {t['f1']:.3f} | no-target P {n['precision']:.3f} "
            f"R {n['recall']:.3f} F1 {n['f1']:.3f} | "
            f"false follows {result['false_follows']}/{result['scenes']}")


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the protocol; 0 on success, 2 on bad arguments or data."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING if args.json else logging.INFO,
                        format="%(levelname)s %(message)s")
    logging.getLogger("followme.core.target.model").setLevel(logging.WARNING)  # one line per target
    try:
        if args.calibration_images < minimum_samples(args.split):
            raise ValueError(f"--calibration-images {args.calibration_images} is too few for "
                             f"--split {args.split:.3f}: the calibration needs >= "
                             f"{minimum_samples(args.split)}")
        if args.from_mot:
            samples = reid_data.load_mot(args.from_mot, args.min_visibility)
        else:
            samples = reid_data.load_dataset(args.data, args.layout, args.masks)
        if args.views > 1:
            if not args.camera_split:
                raise ValueError("--views needs --camera-split (the calibration camera's images "
                                 "get views)")
            samples = reid_data.with_views(samples, args.camera_split[0], args.views)
        metric = metric_params_checked(args.metric, dict(args.metric_param))
        trials, skipped = reid_eval.build_trials(samples, args.calibration_images, args.distractors,
                                                 args.scenes, args.seed, args.camera_split,
                                                 args.drift)
        if not trials:
            raise ValueError(f"no identity has >= {args.calibration_images} calibration images, "
                             f"a test image and >= {args.distractors} distractor identities")
        extractor = make_extractor(args.extractor, **dict(args.param))
        used = sorted({i for t in trials for i in t.calibration + t.test + t.pool})
        start = time.perf_counter()
        features = np.zeros((len(samples), extractor.dim), np.float32)
        features[used] = reid_data.extract_features([samples[i] for i in used], extractor,
                                                    args.batch_size)
        log.info("%d crops through %s in %.1f s", len(used), extractor.name,
                 time.perf_counter() - start)
        common = dict(k=args.k, split=args.split, extractor=extractor.name)
        result = reid_eval.summarise(reid_eval.run_trials(
            trials, features, reid_eval.paper_identifier(**common, **metric)))
        result.update(reid_eval.retrieval_metrics(trials, features))
        if args.adapt:
            if args.metric != "paper":
                raise ValueError("--adapt works with --metric paper only")
            factory = reid_eval.adaptive_identifier(**common, **dict(args.adapt_param))
            result["adapted"] = reid_eval.summarise(reid_eval.run_trials(trials, features, factory))
    except (ValueError, FileNotFoundError) as exc:
        parser.exit(2, f"evaluate_reid: error: {exc}\n")
    settings = dict(protocol="drift" if args.drift else "scenes", extractor=extractor.name,
                    params=dict(args.param), calibration_images=args.calibration_images,
                    split=args.split,
                    k=args.k, distractors=args.distractors, scenes=args.scenes, seed=args.seed,
                    camera_split=args.camera_split, skipped_identities=len(skipped),
                    adapt_params=dict(args.adapt_param) if args.adapt else None, metric=args.metric,
                    metric_params=dict(args.metric_param), views=args.views)
    if args.output_dir:
        os.makedirs(args.output_dir, exist_ok=True)
        with open(os.path.join(args.output_dir, "results.json"), "w") as stream:
            json.dump(dict(result, settings=settings), stream, indent=2)
        for name, part in (("paper", result), ("adapted", result.get("adapted"))):
            if part is not None:
                reid_eval.save_confusion_png(part["confusion"],
                                             os.path.join(args.output_dir, f"confusion_{name}.png"),
                                             f"{extractor.name} {settings['protocol']} ({name})")
    if args.json:
        keys = ("accuracy", "target", "no_target", "rank1", "mAP", "identities")
        out = {key: result[key] for key in keys}
        out["metric"] = args.metric
        if "adapted" in result:
            out["adapted"] = {key: result["adapted"][key]
                              for key in ("accuracy", "target", "no_target")}
        print(json.dumps(out))
    else:
        print(f"{extractor.name}, {settings['protocol']} protocol: {result['identities']} "
              f"identities ({len(skipped)} skipped), {args.calibration_images} calibration images, "
              f"K={args.distractors}, {args.scenes}+{args.scenes} scenes each; "
              f"rank-1 {result['rank1']:.3f} mAP {result['mAP']:.3f}")
        print(_table(args.metric, result))
        if "adapted" in result:
            print(_table("adapted", result["adapted"]))
    return 0
