// mjxbot's "robust" wall-follower (see robustFollow.h). Compiled against ARIA (or the test
// stand-in) with seedFsm.cpp. Its parameters start at mjxbot's defaults; an `mjxbot export` header named by
// -DMJXBOT_GAINS_HEADER="file" at compile time replaces them, and setParameter() at run
// time.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <Aria.h>

#include "robustFollow.h"
#ifdef MJXBOT_GAINS_HEADER
#include MJXBOT_GAINS_HEADER
#endif

namespace {

double clampTo(double value, double low, double high) {
    return value < low ? low : (value > high ? high : value);
}

const double ANGLE_RANGE_MM = 2000;  // beyond this a hit is too uncertain for the angle
const double DEG = 3.14159265358979323846 / 180.0;

// The sonar of the robot's table whose heading is nearest `heading` and within `within`
// (deg): the front-most of those equally near, the lowest index of those equally far
// forward; -1 where none is within.
int facing(const ArRobot *robot, double heading, double within) {
    int best = -1;
    double bestOff = 0, bestX = 0;
    for (int i = 0; i < robot->getNumSonar(); i++) {
        const ArSensorReading *unit = robot->getSonarReading(i);
        double off = fabs(ArMath::fixAngle(unit->getSensorTh() - heading));
        double x = unit->getSensorX();
        if (off <= within && (best == -1 || off < bestOff || (off == bestOff && x > bestX))) {
            best = i;
            bestOff = off;
            bestX = x;
        }
    }
    return best;
}

}  // namespace

// The side (+-90 deg) and oblique (+-50 deg, not the side one) sonars of each side, by
// their headings in the robot's sonar table (ARIA's, from its parameter file).
void RobustFSM::findSonars() {
    for (int side = 0; side < 2; side++) {
        double sign = side == 0 ? 1.0 : -1.0;
        sideSonar[side] = facing(myRobot, 90.0 * sign, 30.0);
        obliqueSonar[side] = facing(myRobot, 50.0 * sign, 20.0);
        if (obliqueSonar[side] == sideSonar[side]) {
            obliqueSonar[side] = -1;
        }
    }
    sonarsFound = true;
}

// The sine of the angle between the heading and the wall on `side` (positive where the
// wall falls away ahead) from the side and oblique sonars' hits, the right side mirrored
// onto the left; false where they do not both see one straight wall within 60 deg of the
// heading, or the robot lacks either sonar.
bool RobustFSM::wallSlope(int side, double *slope) const {
    if (sideSonar[side] < 0 || obliqueSonar[side] < 0) {
        return false;
    }
    double mirror = side == 0 ? 1.0 : -1.0;
    double hit[2][2];
    const int sonars[2] = {sideSonar[side], obliqueSonar[side]};
    for (int k = 0; k < 2; k++) {
        const ArSensorReading *unit = myRobot->getSonarReading(sonars[k]);
        double th = unit->getSensorTh() * mirror * DEG;
        double r = myRobot->getSonarRange(sonars[k]);
        hit[k][0] = unit->getSensorX() + r * cos(th);
        hit[k][1] = unit->getSensorY() * mirror + r * sin(th);
    }
    double r0 = myRobot->getSonarRange(sonars[0]);
    double r1 = myRobot->getSonarRange(sonars[1]);
    double dx = hit[1][0] - hit[0][0], dy = hit[1][1] - hit[0][1];
    *slope = dy / sqrt(dx * dx + dy * dy + 1e-9);
    return r0 < ANGLE_RANGE_MM && r1 < ANGLE_RANGE_MM && dx > 0 &&
           fabs(dy) < tan(60 * DEG) * dx;
}

RobustFSM::RobustFSM() : SeedFsm("RobustFSM") {
    setDefaults();
}

RobustFSM::RobustFSM(const char *name) : SeedFsm(name) {
    setDefaults();
}

void RobustFSM::setDefaults() {
    pGain = 0.2;
    iGain = 0.0;
    dGain = 2.0;
    iMax = 0.0;
    smoothing = 0.5;
    captureMm = 150.0;
    maxTurnDeg = 30.0;
    angleWeight = 0.5;
    entryMm = 650.0;
    cornerMm = 1000.0;
    stallCycles = 5.0;
    backoffMs = 1500.0;
    backoffSpeedMmS = 200.0;
    recoverTurnDeg = 30.0;
#ifdef MJXBOT_GAINS_HEADER
    pGain = MJXBOT_P;
    iGain = MJXBOT_I;
    dGain = MJXBOT_D;
    iMax = MJXBOT_I_MAX;
    smoothing = MJXBOT_SMOOTHING;
    captureMm = MJXBOT_CAPTURE_MM;
    maxTurnDeg = MJXBOT_MAX_TURN_DEG;
    angleWeight = MJXBOT_ANGLE_WEIGHT;
    entryMm = MJXBOT_ENTRY_MM;
    cornerMm = MJXBOT_CORNER_MM;
    stallCycles = MJXBOT_STALL_CYCLES;
    backoffMs = MJXBOT_BACKOFF_MS;
    backoffSpeedMmS = MJXBOT_BACKOFF_SPEED_MM_S;
    recoverTurnDeg = MJXBOT_RECOVER_TURN_DEG;
#endif
    recoverLeft = false;
    recoverSpin = false;
    sonarsFound = false;
    for (int side = 0; side < 2; side++) {
        sideSonar[side] = -1;
        obliqueSonar[side] = -1;
    }
    stalled = false;
    stallCount = 0;
    for (int side = 0; side < 2; side++) {
        filtered[side] = 0;
        iState[side] = 0;
        primed[side] = false;
    }
}

bool RobustFSM::setParameter(const char *name, double value) {
    struct Entry {
        const char *name;
        double *field;
    } entries[] = {
        {"p", &pGain}, {"i", &iGain}, {"d", &dGain}, {"i_max", &iMax},
        {"smoothing", &smoothing}, {"capture_mm", &captureMm},
        {"max_turn_deg", &maxTurnDeg}, {"angle_weight", &angleWeight},
        {"entry_mm", &entryMm}, {"corner_mm", &cornerMm}, {"stall_cycles", &stallCycles},
        {"backoff_ms", &backoffMs}, {"backoff_speed_mm_s", &backoffSpeedMmS},
        {"recover_turn_deg", &recoverTurnDeg},
    };
    for (const Entry &entry : entries) {
        if (strcmp(entry.name, name) == 0) {
            *entry.field = value;
            return true;
        }
    }
    return false;
}

void RobustFSM::printParameters(FILE *out) const {
    fprintf(out, "p=%.17g i=%.17g d=%.17g i_max=%.17g smoothing=%.17g capture_mm=%.17g "
                 "max_turn_deg=%.17g angle_weight=%.17g entry_mm=%.17g corner_mm=%.17g "
                 "stall_cycles=%.17g backoff_ms=%.17g backoff_speed_mm_s=%.17g "
                 "recover_turn_deg=%.17g",
            pGain, iGain, dGain, iMax, smoothing, captureMm, maxTurnDeg, angleWeight,
            entryMm, cornerMm, stallCycles, backoffMs, backoffSpeedMmS, recoverTurnDeg);
}

void RobustFSM::printState(FILE *out) const {
    fprintf(out, " %.17g %.17g %.17g %.17g %d %d", filtered[0], filtered[1], iState[0],
            iState[1], stallCount, recoverLeft ? 1 : 0);
    SeedFsm::printState(out);
}

// The PID on one side's reading: P on the clamped error, I clamped, D on the filtered
// reading's change; the first cycle of a wall starts the filter (no derivative kick).
double RobustFSM::followTurn(int side, double reading) {
    double old = filtered[side];
    double now = primed[side] ? old + smoothing * (reading - old) : reading;
    double rate = primed[side] ? now - old : 0.0;
    double slope;
    if (wallSlope(side, &slope)) {
        // The wall's angle gives the rate the reading changes at, at full speed, no lag.
        double along = FULL_SPEED * 0.1 * slope;
        rate = angleWeight * along + (1.0 - angleWeight) * rate;
    }
    double error = FOLLOW_WALL_DISTANCE - reading;
    double integral = clampTo((primed[side] ? iState[side] : 0.0) + error, -iMax, iMax);
    double output = pGain * clampTo(error, -captureMm, captureMm) + iGain * integral -
                    dGain * rate;
    filtered[side] = now;
    iState[side] = integral;
    primed[side] = true;
    return clampTo(output, -maxTurnDeg, maxTurnDeg);
}

void RobustFSM::forgetWall(int side) {
    primed[side] = false;
}

// A recovery starts after stallCycles stalled cycles in a row, turning toward the more
// open side.
void RobustFSM::beforeStates() {
    if (!sonarsFound) {
        findSonars();
    }
    stalled = myRobot->isLeftMotorStalled() || myRobot->isRightMotorStalled();
    stallCount = stalled ? stallCount + 1 : 0;
    if (currentState != RECOVER && stallCount >= stallCycles) {
        currentState = RECOVER;
        stallCount = 0;
        startedRecover.setToNow();
        recoverLeft = leftSonar > rightSonar;
        recoverSpin = false;
    }
}

// Whether a wall found on one side (0 left, 1 right) may be followed: once the side sonar
// (+-90 deg) sees it within entryMm, not while only the oblique ones see it ahead; always
// on a robot without a side sonar.
bool RobustFSM::mayFollow(int side) const {
    return sideSonar[side] < 0 || myRobot->getSonarRange(sideSonar[side]) <= entryMm;
}

// A wall ahead: stop and turn where the next wall will be at the setpoint.
double RobustFSM::followFrontLimit() const {
    return cornerMm;
}

// Back off turning toward the open side; once backing off has stalled too, only turn. It
// ends on a cycle without a stall.
void RobustFSM::otherState() {
    recoverSpin = recoverSpin || stallCount >= stallCycles;
    speed = recoverSpin ? 0 : -static_cast<int>(backoffSpeedMmS);
    deltaHeading = recoverLeft ? recoverTurnDeg : -recoverTurnDeg;
    if (startedRecover.mSecSince() > backoffMs && !stalled) {
        restartWander();
    }
}
