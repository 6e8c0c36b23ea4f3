<?xml version="1.0" encoding="UTF-8"?>
<testsuite name="(empty)"
	tests="7"
	failures="0"
	disabled="0"
	skipped="7"
	hostname=""
	time="0"
	timestamp="2026-12-25T13:52:31"
	>
	<testcase name="GpuPaths.CheckpointMovesBetweenBackends" classname="GpuPaths.CheckpointMovesBetweenBackends" time="0.0184869" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuPaths.CheckpointMovesBetweenBackends
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuPaths
[ RUN      ] GpuPaths.CheckpointMovesBetweenBackends
/work/main/tests/gpu_paths.cpp:299: Skipped
no CUDA device
[  SKIPPED ] GpuPaths.CheckpointMovesBetweenBackends (0 ms)
[----------] 1 test from GpuPaths (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuPaths.CheckpointMovesBetweenBackends
</system-out>
	</testcase>
	<testcase name="GpuSeeds.SeedsAgreeWithCpu" classname="GpuSeeds.SeedsAgreeWithCpu" time="0.021692" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuSeeds.SeedsAgreeWithCpu
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuSeeds
[ RUN      ] GpuSeeds.SeedsAgreeWithCpu
/work/main/tests/gpu_seeds.cpp:19: Skipped
no CUDA device
[  SKIPPED ] GpuSeeds.SeedsAgreeWithCpu (0 ms)
[----------] 1 test from GpuSeeds (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuSeeds.SeedsAgreeWithCpu
</system-out>
	</testcase>
	<testcase name="GpuSpikes.MappingAgreesWithCpu" classname="GpuSpikes.MappingAgreesWithCpu" time="0.0217559" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuSpikes.MappingAgreesWithCpu
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuSpikes
[ RUN      ] GpuSpikes.MappingAgreesWithCpu
/work/main/tests/gpu_spikes.cpp:15: Skipped
no CUDA device
[  SKIPPED ] GpuSpikes.MappingAgreesWithCpu (0 ms)
[----------] 1 test from GpuSpikes (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuSpikes.MappingAgreesWithCpu
</system-out>
	</testcase>
	<testcase name="GpuSurface.ColourFieldAndMeshAgreeWithCpu" classname="GpuSurface.ColourFieldAndMeshAgreeWithCpu" time="0.0248313" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuSurface.ColourFieldAndMeshAgreeWithCpu
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuSurface
[ RUN      ] GpuSurface.ColourFieldAndMeshAgreeWithCpu
/work/main/tests/gpu_surface.cpp:16: Skipped
no CUDA device
[  SKIPPED ] GpuSurface.ColourFieldAndMeshAgreeWithCpu (0 ms)
[----------] 1 test from GpuSurface (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuSurface.ColourFieldAndMeshAgreeWithCpu
</system-out>
	</testcase>
	<testcase name="GpuSurface.ExtractionIsTheSameMeshOnBothBackends" classname="GpuSurface.ExtractionIsTheSameMeshOnBothBackends" time="0.0211544" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuSurface.ExtractionIsTheSameMeshOnBothBackends
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuSurface
[ RUN      ] GpuSurface.ExtractionIsTheSameMeshOnBothBackends
/work/main/tests/gpu_surface.cpp:49: Skipped
no CUDA device
[  SKIPPED ] GpuSurface.ExtractionIsTheSameMeshOnBothBackends (0 ms)
[----------] 1 test from GpuSurface (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuSurface.ExtractionIsTheSameMeshOnBothBackends
</system-out>
	</testcase>
	<testcase name="GpuSurface.AnisotropicSurfaceAgreesWithCpu" classname="GpuSurface.AnisotropicSurfaceAgreesWithCpu" time="0.0179134" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuSurface.AnisotropicSurfaceAgreesWithCpu
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuSurface
[ RUN      ] GpuSurface.AnisotropicSurfaceAgreesWithCpu
/work/main/tests/gpu_surface.cpp:86: Skipped
no CUDA device
[  SKIPPED ] GpuSurface.AnisotropicSurfaceAgreesWithCpu (0 ms)
[----------] 1 test from GpuSurface (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuSurface.AnisotropicSurfaceAgreesWithCpu
</system-out>
	</testcase>
	<testcase name="GpuTree.FieldForceAndSolveAgreeWithCpu" classname="GpuTree.FieldForceAndSolveAgreeWithCpu" time="0.0171492" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuTree.FieldForceAndSolveAgreeWithCpu
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuTree
[ RUN      ] GpuTree.FieldForceAndSolveAgreeWithCpu
/work/main/tests/gpu_tree.cpp:17: Skipped
no CUDA device
[  SKIPPED ] GpuTree.FieldForceAndSolveAgreeWithCpu (0 ms)
[----------] 1 test from GpuTree (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuTree.FieldForceAndSolveAgreeWithCpu
</system-out>
	</testcase>
</testsuite>
