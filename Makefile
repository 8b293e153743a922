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

# Every target that runs Python first runs tools/bootstrap, which returns at once when
# .venv is up to date. A failing command fails the target with its exit status; for
# pytest that includes 5, "no tests collected", so an empty run is never green.

PYTHON_VENV := .venv/bin/python
PYTEST_ARGS ?= -q

.PHONY: venv demo test bench lint

venv:
	bash tools/bootstrap

demo: venv
	$(PYTHON_VENV) -m antisway_ros demo

test: venv
	$(PYTHON_VENV) -m pytest $(PYTEST_ARGS)

bench: venv
	$(PYTHON_VENV) -m antisway_ros bench

lint: venv
	$(PYTHON_VENV) -m pytest $(PYTEST_ARGS) -m linter
