// Drives the seed's FSM (mjxbot/aria_cpp/wanderAndAvoid.cpp, compiled as-is against the
// ARIA stand-in, mjxbot/aria_cpp/standin/Aria.h) one cycle per input line, with the draws
// of its rand() calls scripted, for tests/test_seed_faithful.py. Modes:
//   harness run [P I D I_MIN I_MAX]  stdin: the robot's sonar table (N, then x y th of
//       each), the raw draw for the constructor's wanderDistance (or -S: glibc's rand()
//       after srand(S) throughout), then per cycle N sonar ranges,
//       x_mm, y_mm, th_deg, time_ms and the next three raw rand() values in the order the
//       branch calls them (TURN_RANDOMLY: angle, sign, wander distance; a FOLLOW state
//       losing its wall: wander distance). Optional args override the seed's gains and
//       integrator clamp after construction. Writes "I <wanderDistance> <rand calls>", then
//       per cycle "R <state> <vel> <deltaHeading> <dState> <iState> <obstacleLeft>
//       <startWanderX> <startWanderY> <wanderDistance> <rand calls> <left> <right> <front>";
//       the seed's own printf lines come before each R line.
//   harness rand N SEED  glibc srand(SEED), then N lines of randomBetween(500, 1500),
//       randomBetween(20, 160), randomBetween(0, 1) through the seed's own randomBetween.
//   harness sectors  stdin: the sonar table, then "start end" pairs; per pair the indices
//       of the sonars getClosestSonarRange(start, end) sees, and its value with every
//       sonar at 5000.
#include <cstdlib>  // first: declares the real rand() before the seed's call is re-routed

#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <math.h>
#include <stdlib.h>

#include "Aria.h"

static int glibcRand() { return rand(); }  // the real one, for the "rand" mode

// The raw values the seed's rand() calls will get this cycle, in the order it will make them.
static int gQueue[4];
static int gQueued = 0;
static int gConsumed = 0;
static bool gUseGlibc = false;
static long gCycle = -1;

static void queueDraws(const int *draws, int count) {
    for (int i = 0; i < count; i++) {
        gQueue[i] = draws[i];
    }
    gQueued = count;
    gConsumed = 0;
}

static int harness_rand() {
    if (gUseGlibc) {
        gConsumed++;
        return glibcRand();
    }
    if (gConsumed >= gQueued) {
        fprintf(stderr, "harness: cycle %ld called rand() more than the %d queued draws\n",
                gCycle, gQueued);
        exit(3);
    }
    return gQueue[gConsumed++];
}

#define rand harness_rand
#include "wanderAndAvoid.cpp"
#undef rand

static int runCycles(int argc, char **argv) {
    ArRobot robot;
    if (!readSonarTable(&robot)) {
        fprintf(stderr, "harness: missing or bad sonar table\n");
        return 2;
    }
    int initialDraw;
    if (scanf("%d", &initialDraw) != 1) {
        fprintf(stderr, "harness: missing the initial wanderDistance draw\n");
        return 2;
    }
    // A negative first number -S: use glibc's own rand() after srand(S), ignoring the
    // draws given with each cycle.
    if (initialDraw < 0) {
        srand((unsigned)(-initialDraw));
        gUseGlibc = true;
    }
    queueDraws(&initialDraw, 1);
    gConsumed = 0;
    FSM fsm;
    fsm.setRobot(&robot);
    if (argc == 7) {
        pGain = atof(argv[2]);
        iGain = atof(argv[3]);
        dGain = atof(argv[4]);
        iMin = atof(argv[5]);
        iMax = atof(argv[6]);
    } else if (argc != 2) {
        fprintf(stderr, "harness: run takes no gains or all five (P I D I_MIN I_MAX)\n");
        return 2;
    }
    printf("I %.17g %d\n", fsm.wanderDistance, gConsumed);

    for (gCycle = 0;; gCycle++) {
        const int sonars = robot.getNumSonar();
        int ranges[ArRobot::MAX_SONAR];
        int n = scanf("%d", &ranges[0]);
        if (n == EOF) {
            break;  // end of input
        }
        for (int i = 1; i < sonars; i++) {
            n += scanf("%d", &ranges[i]);
        }
        double x, y, th;
        long long timeMs;
        int draws[3];  // turn_angle, turn_sign, wander_distance
        n += scanf("%lf %lf %lf %lld %d %d %d", &x, &y, &th, &timeMs, &draws[0], &draws[1],
                   &draws[2]);
        if (n != sonars + 7) {
            fprintf(stderr, "harness: cycle %ld is incomplete\n", gCycle);
            return 2;
        }
        for (int i = 0; i < sonars; i++) {
            robot.setSonarRange(i, ranges[i]);
        }
        robot.setPose(x, y, th);
        ArTime::harnessNowMs() = timeMs;

        // The draws this state's branch of fire() may take, in the order it takes them.
        switch (gUseGlibc ? -1 : static_cast<int>(fsm.currentState)) {
        case FSM::TURN_RANDOMLY:
            queueDraws(draws, 3);
            break;
        case FSM::FOLLOW_WALL_LEFT:
        case FSM::FOLLOW_WALL_RIGHT:
            queueDraws(draws, 1);
            break;
        default:
            queueDraws(draws, 0);
            break;
        }

        ArActionDesired *desired = fsm.fire(ArActionDesired());
        printf("R %d %.17g %.17g %.17g %.17g %d %.17g %.17g %.17g %d %.17g %.17g %.17g\n",
               (int)fsm.currentState, desired->getVel(), desired->getDeltaHeading(), dState,
               iState, (int)obstacleLeft, fsm.startWanderX, fsm.startWanderY,
               fsm.wanderDistance, gConsumed, fsm.leftSonar, fsm.rightSonar, fsm.frontSonar);
    }
    return 0;
}

static int drawRandom(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "harness: rand takes N SEED\n");
        return 2;
    }
    long count = atol(argv[2]);
    srand((unsigned)strtoul(argv[3], NULL, 10));
    gUseGlibc = true;
    for (long i = 0; i < count; i++) {
        int wander = randomBetween(500, 1500);
        int angle = randomBetween(20, 160);
        int sign = randomBetween(0, 1);
        printf("%d %d %d\n", wander, angle, sign);
    }
    return 0;
}

static int listSectors() {
    ArRobot robot;
    if (!readSonarTable(&robot)) {
        fprintf(stderr, "harness: missing or bad sonar table\n");
        return 2;
    }
    double start, end;
    while (scanf("%lf %lf", &start, &end) == 2) {
        printf("%d", robot.getClosestSonarRange(start, end));
        for (int i = 0; i < robot.getNumSonar(); i++) {
            robot.setSonarRange(i, 1);
            if (robot.getClosestSonarRange(start, end) == 1) {
                printf(" %d", i);
            }
            robot.setSonarRange(i, 5000);
        }
        printf("\n");
    }
    return 0;
}

int main(int argc, char **argv) {
    if (argc >= 2 && strcmp(argv[1], "run") == 0) {
        return runCycles(argc, argv);
    }
    if (argc >= 2 && strcmp(argv[1], "rand") == 0) {
        return drawRandom(argc, argv);
    }
    if (argc >= 2 && strcmp(argv[1], "sectors") == 0) {
        return listSectors();
    }
    fprintf(stderr, "usage: harness run [P I D I_MIN I_MAX] | rand N SEED | sectors\n");
    return 2;
}
