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
	<testcase name="BackendAgreement.DamBreakCpuVsCuda" classname="BackendAgreement.DamBreakCpuVsCuda" time="0.0236653" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = BackendAgreement.DamBreakCpuVsCuda
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from BackendAgreement
[ RUN      ] BackendAgreement.DamBreakCpuVsCuda
/work/main/tests/gpu_agreement.cpp:16: Skipped
no CUDA device
[  SKIPPED ] BackendAgreement.DamBreakCpuVsCuda (0 ms)
[----------] 1 test from BackendAgreement (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] BackendAgreement.DamBreakCpuVsCuda
</system-out>
	</testcase>
	<testcase name="BackendAgreement.DfsphDamBreakCpuVsCuda" classname="BackendAgreement.DfsphDamBreakCpuVsCuda" time="0.0180728" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = BackendAgreement.DfsphDamBreakCpuVsCuda
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from BackendAgreement
[ RUN      ] BackendAgreement.DfsphDamBreakCpuVsCuda
/work/main/tests/gpu_dfsph.cpp:38: Skipped
no CUDA device
[  SKIPPED ] BackendAgreement.DfsphDamBreakCpuVsCuda (0 ms)
[----------] 1 test from BackendAgreement (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] BackendAgreement.DfsphDamBreakCpuVsCuda
</system-out>
	</testcase>
	<testcase name="GpuCheckpoint.RestoredRunMatchesUninterrupted" classname="GpuCheckpoint.RestoredRunMatchesUninterrupted" time="0.0260214" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuCheckpoint.RestoredRunMatchesUninterrupted
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuCheckpoint
[ RUN      ] GpuCheckpoint.RestoredRunMatchesUninterrupted
/work/main/tests/gpu_checkpoint.cpp:33: Skipped
no CUDA device
[  SKIPPED ] GpuCheckpoint.RestoredRunMatchesUninterrupted (0 ms)
[----------] 1 test from GpuCheckpoint (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuCheckpoint.RestoredRunMatchesUninterrupted
</system-out>
	</testcase>
	<testcase name="GpuMagnetics.SweepsSolveAndForceAgreeWithCpu" classname="GpuMagnetics.SweepsSolveAndForceAgreeWithCpu" time="0.0210291" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = GpuMagnetics.SweepsSolveAndForceAgreeWithCpu
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from GpuMagnetics
[ RUN      ] GpuMagnetics.SweepsSolveAndForceAgreeWithCpu
/work/main/tests/gpu_magnetics.cpp:29: Skipped
no CUDA device
[  SKIPPED ] GpuMagnetics.SweepsSolveAndForceAgreeWithCpu (0 ms)
[----------] 1 test from GpuMagnetics (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] GpuMagnetics.SweepsSolveAndForceAgreeWithCpu
</system-out>
	</testcase>
	<testcase name="NeighborSearchGpu.UniformCloudMatchesBruteForceCuda" classname="NeighborSearchGpu.UniformCloudMatchesBruteForceCuda" time="0.0206632" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = NeighborSearchGpu.UniformCloudMatchesBruteForceCuda
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from NeighborSearchGpu
[ RUN      ] NeighborSearchGpu.UniformCloudMatchesBruteForceCuda
/work/main/tests/gpu_neighbors.cpp:9: Skipped
no CUDA device
[  SKIPPED ] NeighborSearchGpu.UniformCloudMatchesBruteForceCuda (0 ms)
[----------] 1 test from NeighborSearchGpu (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] NeighborSearchGpu.UniformCloudMatchesBruteForceCuda
</system-out>
	</testcase>
	<testcase name="NeighborSearchGpu.ClusteredCloudMatchesBruteForceCuda" classname="NeighborSearchGpu.ClusteredCloudMatchesBruteForceCuda" time="0.0178266" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = NeighborSearchGpu.ClusteredCloudMatchesBruteForceCuda
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from NeighborSearchGpu
[ RUN      ] NeighborSearchGpu.ClusteredCloudMatchesBruteForceCuda
/work/main/tests/gpu_neighbors.cpp:13: Skipped
no CUDA device
[  SKIPPED ] NeighborSearchGpu.ClusteredCloudMatchesBruteForceCuda (0 ms)
[----------] 1 test from NeighborSearchGpu (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (4 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] NeighborSearchGpu.ClusteredCloudMatchesBruteForceCuda
</system-out>
	</testcase>
	<testcase name="NeighborSearchGpu.HalfCellGridMatchesBruteForceCuda" classname="NeighborSearchGpu.HalfCellGridMatchesBruteForceCuda" time="0.0148715" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = NeighborSearchGpu.HalfCellGridMatchesBruteForceCuda
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from NeighborSearchGpu
[ RUN      ] NeighborSearchGpu.HalfCellGridMatchesBruteForceCuda
/work/main/tests/gpu_neighbors.cpp:17: Skipped
no CUDA device
[  SKIPPED ] NeighborSearchGpu.HalfCellGridMatchesBruteForceCuda (0 ms)
[----------] 1 test from NeighborSearchGpu (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] NeighborSearchGpu.HalfCellGridMatchesBruteForceCuda
</system-out>
	</testcase>
	<testcase name="NeighborSearchGpu.SamePermutationAsCpu" classname="NeighborSearchGpu.SamePermutationAsCpu" time="0.0157372" status="notrun">
		<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/>
		<system-out>Running main() from ./googletest/src/gtest_main.cc
Note: Google Test filter = NeighborSearchGpu.SamePermutationAsCpu
[==========] Running 1 test from 1 test suite.
[----------] Global test environment set-up.
[----------] 1 test from NeighborSearchGpu
[ RUN      ] NeighborSearchGpu.SamePermutationAsCpu
/work/main/tests/gpu_neighbors.cpp:21: Skipped
no CUDA device
[  SKIPPED ] NeighborSearchGpu.SamePermutationAsCpu (0 ms)
[----------] 1 test from NeighborSearchGpu (0 ms total)

[----------] Global test environment tear-down
[==========] 1 test from 1 test suite ran. (0 ms total)
[  PASSED  ] 0 tests.
[  SKIPPED ] 1 test, listed below:
[  SKIPPED ] NeighborSearchGpu.SamePermutationAsCpu
</system-out>
	</testcase>
</testsuite>
