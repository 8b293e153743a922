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
"""Domain errors of antisway_ros: each names the offending field and its allowed range."""

__all__ = ['AntiswayError', 'ParameterError', 'ScenarioError', 'TargetRefused']


class AntiswayError(ValueError):
    """Base class of every domain error raised by antisway_ros."""


class ParameterError(AntiswayError):
    """A crane, drive or controller parameter is outside its allowed range."""


class TargetRefused(AntiswayError):
    """A valid target the law cannot take now (a fault is latched): it is not kept."""


class ScenarioError(AntiswayError):
    """A scenario file is malformed or names an invalid value."""


class BagError(AntiswayError):
    """A run recording (rosbag2 folder) is missing, damaged or lacks an expected topic."""
