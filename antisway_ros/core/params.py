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
Declarative parameter tables: one source for defaults, ranges, units and validation.

The ROS nodes build their ``ParameterDescriptor``s from these tables and the core uses
them to validate configurations, so a range is written once.
"""

from dataclasses import dataclass
import math
from typing import Any, Mapping, Optional, Sequence, Tuple

from .errors import ParameterError

__all__ = ['ParamSpec', 'check_value', 'check_mapping', 'spec_by_name', 'INF_SPELLINGS']

#: Text that stands for +inf where a parameter admits it (YAML's ``.inf``; strict JSON
#: has no infinity, so configurations are written there with ``'inf'``).
INF_SPELLINGS = ('inf', '.inf')


@dataclass(frozen=True)
class ParamSpec:
    """
    One parameter: name, default, allowed range or choices, unit and meaning.

    ``low``/``high`` bound float and int parameters (inclusive unless
    ``low_open``, which excludes the lower bound, e.g. a strictly positive speed).
    ``choices`` lists the allowed values of a string parameter.
    ``runtime`` says whether a running node may accept a change.
    ``allow_inf`` admits +inf (for example an ideal drive's acceleration limit).
    """

    name: str
    default: Any
    description: str
    unit: str = ''
    low: Optional[float] = None
    high: Optional[float] = None
    low_open: bool = False
    choices: Tuple[str, ...] = ()
    runtime: bool = True
    allow_inf: bool = False

    @property
    def kind(self) -> type:
        """Python type of the value: bool, int, float or str."""
        return type(self.default)

    def range_text(self) -> str:
        """Human-readable allowed range, used in every error message."""
        if self.choices:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        if self.kind is bool:
            return 'true or false'
        if self.kind is str:
            return 'any text'
        lo = '-inf' if self.low is None else f'{self.low:g}'
        hi = 'inf' if self.high is None else f'{self.high:g}'
        bracket = '(' if self.low_open else '['
        return f'{bracket}{lo}, {hi}]' + (f' {self.unit}' if self.unit else '')


def check_value(spec: ParamSpec, value: Any, *, where: str = '') -> Any:
    """
    Coerce and validate one value against its spec.

    Returns the value converted to the spec's type; raises ParameterError naming the
    field (prefixed by ``where``) and the allowed range otherwise.
    """
    field = f'{where}{spec.name}'
    kind = spec.kind
    if kind is bool:
        if not isinstance(value, bool):
            raise ParameterError(f'{field} must be true or false, got {value!r}')
        return value
    if kind is str:
        if not isinstance(value, str) or (spec.choices and value not in spec.choices):
            raise ParameterError(f'{field} must be {spec.range_text()}, got {value!r}')
        return value
    if spec.allow_inf and value in INF_SPELLINGS:
        return math.inf  # how YAML and strict JSON write an unbounded limit
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f'{field} must be a number in {spec.range_text()}, got {value!r}')
    if kind is int:
        if float(value) != int(value):
            raise ParameterError(f'{field} must be a whole number in {spec.range_text()}, '
                                 f'got {value!r}')
        value = int(value)
    else:
        value = float(value)
    if math.isinf(value) and value > 0 and spec.allow_inf:
        return value
    if not math.isfinite(value):
        raise ParameterError(f'{field} must be finite, in {spec.range_text()}, got {value!r}')
    too_low = spec.low is not None and (value <= spec.low if spec.low_open else value < spec.low)
    too_high = spec.high is not None and value > spec.high
    if too_low or too_high:
        raise ParameterError(f'{field} = {value:g} is outside {spec.range_text()}')
    return value


def spec_by_name(specs: Sequence[ParamSpec]) -> Mapping[str, ParamSpec]:
    """Index a parameter table by name."""
    return {s.name: s for s in specs}


def check_mapping(specs: Sequence[ParamSpec], values: Mapping[str, Any], *,
                  where: str = '') -> dict:
    """
    Validate a mapping of overrides against a table and fill in the defaults.

    Unknown keys are an error (a misspelt parameter must not be silently ignored).
    """
    table = spec_by_name(specs)
    unknown = sorted(set(values) - set(table))
    if unknown:
        raise ParameterError(f'{where}unknown parameter(s) {", ".join(unknown)}; '
                             f'known: {", ".join(sorted(table))}')
    out = {}
    for name, spec in table.items():
        out[name] = check_value(spec, values.get(name, spec.default), where=where)
    return out
