<?xml version="1.0" encoding="UTF-8"?>
<testsuite name="(empty)"
	tests="8"
	failures="0"
	disabled="0"
	skipped="8"
	hostname=""
	time="0"
	timestamp="2026-12-25T13:52:31"
	>
	<testcase name="GpuPaths.JacobiSolverAgreesWithCpu" classname="GpuPaths.JacobiSolverAgreesWithCpu" time="0.0118983" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuPaths.JacobiSolverAgreesWithCpu
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuPaths
[ RUN      ] GpuPaths.JacobiSolverAgreesWithCpu
/work/main/tests/gpu_paths.cpp:118: Skipped
no CUDA device
[  SKIPPED ] GpuPaths.JacobiSolverAgreesWithCpu (0 ms)
[----------] 1 test from GpuPaths (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuPaths.JacobiSolverAgreesWithCpu
</system-out>
	</testcase>
	<testcase name="GpuPaths.NoneSolverAgreesWithCpu" classname="GpuPaths.NoneSolverAgreesWithCpu" time="0.0294443" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuPaths.NoneSolverAgreesWithCpu
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuPaths
[ RUN      ] GpuPaths.NoneSolverAgreesWithCpu
/work/main/tests/gpu_paths.cpp:124: Skipped
no CUDA device
[  SKIPPED ] GpuPaths.NoneSolverAgreesWithCpu (0 ms)
[----------] 1 test from GpuPaths (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (4 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuPaths.NoneSolverAgreesWithCpu
</system-out>
	</testcase>
	<testcase name="GpuPaths.SurfaceTractionAgreesWithCpu" classname="GpuPaths.SurfaceTractionAgreesWithCpu" time="0.0253481" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuPaths.SurfaceTractionAgreesWithCpu
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuPaths
[ RUN      ] GpuPaths.SurfaceTractionAgreesWithCpu
/work/main/tests/gpu_paths.cpp:132: Skipped
no CUDA device
[  SKIPPED ] GpuPaths.SurfaceTractionAgreesWithCpu (0 ms)
[----------] 1 test from GpuPaths (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuPaths.SurfaceTractionAgreesWithCpu
</system-out>
	</testcase>
	<testcase name="GpuPaths.WendlandSupport3AgreesWithCpu" classname="GpuPaths.WendlandSupport3AgreesWithCpu" time="0.0213375" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuPaths.WendlandSupport3AgreesWithCpu
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuPaths
[ RUN      ] GpuPaths.WendlandSupport3AgreesWithCpu
/work/main/tests/gpu_paths.cpp:138: Skipped
no CUDA device
[  SKIPPED ] GpuPaths.WendlandSupport3AgreesWithCpu (0 ms)
[----------] 1 test from GpuPaths (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuPaths.WendlandSupport3AgreesWithCpu
</system-out>
	</testcase>
	<testcase name="GpuPaths.FluidOnAMagnetBodyAgreesWithCpu" classname="GpuPaths.FluidOnAMagnetBodyAgreesWithCpu" time="0.0242917" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuPaths.FluidOnAMagnetBodyAgreesWithCpu
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuPaths
[ RUN      ] GpuPaths.FluidOnAMagnetBodyAgreesWithCpu
/work/main/tests/gpu_paths.cpp:146: Skipped
no CUDA device
[  SKIPPED ] GpuPaths.FluidOnAMagnetBodyAgreesWithCpu (0 ms)
[----------] 1 test from GpuPaths (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuPaths.FluidOnAMagnetBodyAgreesWithCpu
</system-out>
	</testcase>
	<testcase name="GpuPaths.DfsphWithSeedsAgreesWithCpu" classname="GpuPaths.DfsphWithSeedsAgreesWithCpu" time="0.0135857" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuPaths.DfsphWithSeedsAgreesWithCpu
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuPaths
[ RUN      ] GpuPaths.DfsphWithSeedsAgreesWithCpu
/work/main/tests/gpu_paths.cpp:168: Skipped
no CUDA device
[  SKIPPED ] GpuPaths.DfsphWithSeedsAgreesWithCpu (0 ms)
[----------] 1 test from GpuPaths (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuPaths.DfsphWithSeedsAgreesWithCpu
</system-out>
	</testcase>
	<testcase name="GpuPaths.SeedCountUpdatesAgreeWithCpu" classname="GpuPaths.SeedCountUpdatesAgreeWithCpu" time="0.0169928" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuPaths.SeedCountUpdatesAgreeWithCpu
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuPaths
[ RUN      ] GpuPaths.SeedCountUpdatesAgreeWithCpu
/work/main/tests/gpu_paths.cpp:192: Skipped
no CUDA device
[  SKIPPED ] GpuPaths.SeedCountUpdatesAgreeWithCpu (0 ms)
[----------] 1 test from GpuPaths (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuPaths.SeedCountUpdatesAgreeWithCpu
</system-out>
	</testcase>
	<testcase name="GpuPaths.FieldLinesGridAndSurfaceFieldAgreeWithCpu" classname="GpuPaths.FieldLinesGridAndSurfaceFieldAgreeWithCpu" time="0.0144204" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuPaths.FieldLinesGridAndSurfaceFieldAgreeWithCpu
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuPaths
[ RUN      ] GpuPaths.FieldLinesGridAndSurfaceFieldAgreeWithCpu
/work/main/tests/gpu_paths.cpp:240: Skipped
no CUDA device
[  SKIPPED ] GpuPaths.FieldLinesGridAndSurfaceFieldAgreeWithCpu (0 ms)
[----------] 1 test from GpuPaths (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuPaths.FieldLinesGridAndSurfaceFieldAgreeWithCpu
</system-out>
	</testcase>
</testsuite>
