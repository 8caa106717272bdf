// Drives one of mjxbot's C++ twins (mjxbot/aria_cpp/robustFollow.cpp, with -DMJXBOT_FIXED
// fixedFollow.cpp, or with -DMJXBOT_LASER laserFollow.cpp, each with seedFsm.cpp,
// compiled as-is against the Aria.h stand-in) one cycle per input line, for
// tests/test_robust_faithful.py, test_fixed_faithful.py and test_laser_faithful.py.
// Usage:
//   twin_harness SRAND [NAME=VALUE]...   glibc's srand(SRAND) before the constructor, then
//       the parameters given; stdin: the robot's sonar table (N, then x y th of each),
//       for the laser twin the laser (M, its x y mm, then M bearings deg), then per
//       cycle: N sonar ranges, (the laser's M ranges,) x_mm, y_mm, th_deg, time_ms,
//       stalled (0/1; the fixed controller does not look at stalls). Writes "P
//       <parameters>", then per cycle "R <state> <vel> <deltaHeading>" and the twin's
//       state: robust: <filtered left> <filtered right> <iState left> <iState right>
//       <stallCount> <obstacleLeft> <recoverLeft>; fixed: <dState left> <dState right>
//       <iState left> <iState right> <obstacleLeft>; then both: <startWanderX>
//       <startWanderY> <wanderDistance> <left> <right> <front>.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "Aria.h"
#include "seedFsm.cpp"
#if defined(MJXBOT_FIXED)
#include "fixedFollow.cpp"
typedef FixedFSM Twin;
#elif defined(MJXBOT_LASER)
#include "robustFollow.cpp"
#include "laserFollow.cpp"
typedef LaserFSM Twin;
#else
#include "robustFollow.cpp"
typedef RobustFSM Twin;
#endif

// The twin's own state after a cycle.
static void printState(const Twin &fsm) {
#ifdef MJXBOT_FIXED
    printf(" %.17g %.17g %.17g %.17g %d", fsm.dState[0], fsm.dState[1], fsm.iState[0],
           fsm.iState[1], fsm.obstacleLeft ? 1 : 0);
#else
    printf(" %.17g %.17g %.17g %.17g %d %d %d", fsm.filtered[0], fsm.filtered[1],
           fsm.iState[0], fsm.iState[1], fsm.stallCount, fsm.obstacleLeft ? 1 : 0,
           fsm.recoverLeft ? 1 : 0);
#endif
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: twin_harness SRAND [NAME=VALUE]...\n");
        return 2;
    }
    srand(static_cast<unsigned>(strtoul(argv[1], NULL, 10)));
    ArRobot robot;
    if (!readSonarTable(&robot)) {
        fprintf(stderr, "twin_harness: missing or bad sonar table\n");
        return 2;
    }
    ArLaser laser;
#ifdef MJXBOT_LASER
    int beams = 0;
    double laserX, laserY;
    if (scanf("%d %lf %lf", &beams, &laserX, &laserY) != 3 || beams < 1) {
        fprintf(stderr, "twin_harness: missing or bad laser\n");
        return 2;
    }
    std::vector<double> bearings(beams);
    for (int i = 0; i < beams; i++) {
        if (scanf("%lf", &bearings[i]) != 1) {
            fprintf(stderr, "twin_harness: missing or bad laser bearings\n");
            return 2;
        }
    }
    laser.setSensorPosition(laserX, laserY);
    laser.setBearings(bearings);
    robot.setLaser(&laser);
#endif
    const int laserReadings = static_cast<int>(laser.getNumReadings());
    Twin fsm;
    fsm.setRobot(&robot);
    for (int k = 2; k < argc; k++) {
        char name[64];
        double value;
        if (sscanf(argv[k], "%63[^=]=%lf", name, &value) != 2 || !fsm.setParameter(name, value)) {
            fprintf(stderr, "twin_harness: bad parameter '%s'\n", argv[k]);
            return 2;
        }
    }
    printf("P ");
    fsm.printParameters(stdout);
    printf("\n");
    for (long cycle = 0;; cycle++) {
        const int sonars = robot.getNumSonar();
        if (scanf(" ") == EOF || feof(stdin)) {
            break;  // no more cycles
        }
        std::vector<int> ranges(sonars + laserReadings);  // the sonar's, then the laser's
        int n = 0;
        for (size_t i = 0; i < ranges.size(); i++) {
            n += scanf("%d", &ranges[i]);
        }
        double x, y, th;
        long long timeMs;
        int stalled;
        n += scanf("%lf %lf %lf %lld %d", &x, &y, &th, &timeMs, &stalled);
        if (n != sonars + laserReadings + 5) {
            fprintf(stderr, "twin_harness: cycle %ld is incomplete\n", cycle);
            return 2;
        }
        for (int i = 0; i < sonars; i++) {
            robot.setSonarRange(i, ranges[i]);
        }
        for (int i = 0; i < laserReadings; i++) {
            laser.setRange(i, ranges[sonars + i]);
        }
        robot.setPose(x, y, th);
        robot.setStalled(stalled != 0);
        ArTime::harnessNowMs() = timeMs;
        ArActionDesired *desired = fsm.fire(ArActionDesired());
        printf("R %d %.17g %.17g", static_cast<int>(fsm.currentState), desired->getVel(),
               desired->getDeltaHeading());
        printState(fsm);
        printf(" %.17g %.17g %.17g %.17g %.17g %.17g\n", fsm.startWanderX, fsm.startWanderY,
               fsm.wanderDistance, fsm.leftSonar, fsm.rightSonar, fsm.frontSonar);
    }
    return 0;
}
