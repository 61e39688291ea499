# Copyright 2026 eh-bench maintainers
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

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "eh_msgs_util"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml", "LICENSE"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,  # the compiled kernels (jit.py) read their sources
    maintainer="eh-bench maintainers",
    maintainer_email="maintainers@eh-bench.invalid",
    description="Servo bench message contract, topic names, QoS, time helpers, recorder and live view.",
    license="Apache-2.0",
    license_files=["LICENSE"],  # the repository's LICENSE (a link to it), also installed to share/<package>
    extras_require={"test": ["pytest"]},
    entry_points={
        "console_scripts": [
            "recorder_node = eh_msgs_util.recorder_node:main",
            "live_node = eh_msgs_util.live_node:main",
        ],
    },
)
