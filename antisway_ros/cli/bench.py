# Copyright 2026 The antisway_ros authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.
"""
``bench [--quick] [--resume] [--output-dir DIR] [--markdown FILE] ...``: run the benchmarks.

Writes ``BENCHMARKS.md`` (tables, how each number was measured, links to the plots),
the PNG plots and ``results.json`` (the raw results) into ``docs/bench/``, from a fixed
seed.  The full run takes about 20 minutes of two idle cores (the off-model crane
families and the minimum-time grid dominate: the law plans inline, and re-plans);
``--quick`` runs smaller sweeps.  Each finished section is saved in
``DIR/results.partial.json``; ``--resume`` takes those up after an interruption (same
settings and commit).  Exit status: 0 on success, 2 for bad arguments or a bad
reference scenario.
"""

import argparse
import sys

from ..bench.common import BenchSettings, DEFAULT_SCENARIO
from ..bench.runner import run_benchmarks
from ..core.errors import AntiswayError

__all__ = ['main']


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'must be an integer >= 1, got {text!r}') from None
    if value < 1:
        raise argparse.ArgumentTypeError(f'must be an integer >= 1, got {text!r}')
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'must be an integer in [0, 2**31 - 1], '
                                         f'got {text!r}') from None
    if not 0 <= value < 2 ** 31:
        raise argparse.ArgumentTypeError(f'must be an integer in [0, 2**31 - 1], got {text!r}')
    return value


def main(argv=None) -> int:
    """Entry point of ``ros2 run antisway_ros bench`` / ``make bench``."""
    parser = argparse.ArgumentParser(
        prog='bench', description='Benchmark the anti-sway law: optimality against the LP '
        'minimum time, the alternatives on the reference move, robustness sweeps and '
        'computational figures. Writes BENCHMARKS.md, PNG plots and results.json.')
    parser.add_argument('--quick', action='store_true',
                        help='smaller sweeps and fewer states (a few minutes)')
    parser.add_argument('--output-dir', default='docs/bench', metavar='DIR',
                        help='folder for the plots and results.json (default: docs/bench)')
    parser.add_argument('--markdown', default='BENCHMARKS.md', metavar='FILE',
                        help='report to write (default: BENCHMARKS.md)')
    parser.add_argument('--scenario', default=str(DEFAULT_SCENARIO), metavar='FILE',
                        help='reference scenario (default: config/scenarios/nominal_20m.yaml)')
    parser.add_argument('--workers', type=_positive_int, default=2,
                        help='processes for the simulation sweeps (default: 2)')
    parser.add_argument('--seed', type=_seed, default=BenchSettings().seed,
                        help=f'seed of the random initial states of the optimality benchmark '
                        f'(default: {BenchSettings().seed}; the runs use the scenario seed)')
    parser.add_argument('--no-ros', action='store_true',
                        help='skip the ROS node measurements')
    parser.add_argument('--resume', action='store_true',
                        help='take up the sections an interrupted run with the same settings '
                        'and code saved in DIR/results.partial.json')
    args = parser.parse_args(argv)
    make = BenchSettings.quick if args.quick else BenchSettings.full
    settings = make(workers=args.workers, seed=args.seed, ros=not args.no_ros)
    try:
        run_benchmarks(settings, args.scenario, args.output_dir, args.markdown,
                       log=lambda text: print(text, file=sys.stderr, flush=True),
                       resume=args.resume)
    except AntiswayError as err:
        print(f'bench: {err}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
