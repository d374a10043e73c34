# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Design campaigns (``msm_sweep``): many closed-loop runs of the pure core, no rclpy.

:mod:`.schema` fixes what one run takes (:class:`~.schema.Case`) and gives
(:data:`~.schema.RESULT_FIELDS`); the runners turn a list of cases into a list of results.
"""
