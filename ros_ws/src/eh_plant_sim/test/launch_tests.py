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

"""What this package's launch_testing tests share.

They include the installed launch files with ``eh_msgs_util.launch_support.include``,
as the launch files include each other. Importing this module skips the importing test
module where launch_testing is missing (a venv of the ROS 2 wheels): launch_testing
comes with a ROS 2 install, not from PyPI.
"""

import pytest

pytest.importorskip(
    "launch_testing", reason="launch_testing is not installed (it comes with a ROS 2 install, not from PyPI)"
)

#: How long a launched run may take to finish.
TIMEOUT_S = 120.0
