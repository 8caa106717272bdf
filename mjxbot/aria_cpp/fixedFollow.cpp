// mjxbot's "fixed" controller (see fixedFollow.h). Compiled against ARIA (or the test
// stand-in). Its gains start at the seed's (P=0.02, I=0, D=2, clamp 0); an `mjxbot export`
// header named by -DMJXBOT_GAINS_HEADER="file" at compile time replaces them, and
// setParameter() at run time.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <Aria.h>

#include "fixedFollow.h"
#ifdef MJXBOT_GAINS_HEADER
#include MJXBOT_GAINS_HEADER
#endif

namespace {

// The seed's randomBetween: rand() % (max - min + 1) + min.
int fixedRandomBetween(int min, int max) {
    return rand() % (max - min + 1) + min;
}

}  // namespace

FixedFSM::FixedFSM() : ArAction("FixedFSM") {
    pGain = 0.02;
    iGain = 0.0;
    dGain = 2.0;
    iMin = 0.0;
    iMax = 0.0;
#ifdef MJXBOT_GAINS_HEADER
    pGain = MJXBOT_P_GAIN;
    iGain = MJXBOT_I_GAIN;
    dGain = MJXBOT_D_GAIN;
    iMin = MJXBOT_I_MIN;
    iMax = MJXBOT_I_MAX;
#endif
    currentState = WANDER;
    startWanderX = 0;
    startWanderY = 0;
    wanderDistance = fixedRandomBetween(500, 1500);
    speed = FULL_SPEED;
    deltaHeading = 0;
    leftSonar = rightSonar = frontSonar = 0;
    obstacleLeft = false;
    for (int side = 0; side < 2; side++) {
        dState[side] = 0;
        iState[side] = 0;
        primed[side] = false;
    }
}

bool FixedFSM::setParameter(const char *name, double value) {
    struct Entry {
        const char *name;
        double *field;
    } entries[] = {{"p", &pGain}, {"i", &iGain}, {"d", &dGain}, {"i_min", &iMin},
                   {"i_max", &iMax}};
    for (const Entry &entry : entries) {
        if (strcmp(entry.name, name) == 0) {
            *entry.field = value;
            return true;
        }
    }
    return false;
}

void FixedFSM::printParameters(FILE *out) const {
    fprintf(out, "p=%.17g i=%.17g d=%.17g i_min=%.17g i_max=%.17g", pGain, iGain, dGain,
            iMin, iMax);
}

// The seed's updatePID on one side's state; a wall's first cycle has no derivative.
double FixedFSM::updatePID(int side, double error, double position) {
    double previous = primed[side] ? dState[side] : position;
    iState[side] += error;
    if (iState[side] > iMax) {
        iState[side] = iMax;
    } else if (iState[side] < iMin) {
        iState[side] = iMin;
    }
    double output = pGain * error + iGain * iState[side] - dGain * (position - previous);
    dState[side] = position;
    primed[side] = true;
    return output;
}

void FixedFSM::restartWander() {
    currentState = WANDER;
    startWanderX = myRobot->getX();
    startWanderY = myRobot->getY();
}

ArActionDesired *FixedFSM::fire(ArActionDesired) {
    leftSonar = myRobot->getClosestSonarRange(-20, 100);
    rightSonar = myRobot->getClosestSonarRange(-100, 20);
    frontSonar = myRobot->getClosestSonarRange(-20, 20);
    double dx = myRobot->getX() - startWanderX, dy = myRobot->getY() - startWanderY;
    double currentDistance = sqrt(dx * dx + dy * dy);

    switch (currentState) {
    case WANDER:
        speed = FULL_SPEED;
        deltaHeading = 0;
        if (frontSonar < OBSTACLE_DISTANCE + 1000) {
            currentState = OBSTACLE_INFRONT;
            obstacleLeft = leftSonar < rightSonar;
        } else if (leftSonar < FIND_WALL_DISTANCE) {
            currentState = FOLLOW_WALL_LEFT;
        } else if (rightSonar < FIND_WALL_DISTANCE) {
            currentState = FOLLOW_WALL_RIGHT;
        }
        if (currentState == WANDER && currentDistance > wanderDistance) {
            currentState = TURN_RANDOMLY;
            startedRandom.setToNow();
        }
        break;

    case OBSTACLE_INFRONT:
        speed = 0;
        deltaHeading = obstacleLeft ? -30 : 30;
        if (frontSonar >= OBSTACLE_DISTANCE + 1000) {
            restartWander();
        }
        break;

    case TURN_RANDOMLY:
        speed = 0;
        deltaHeading = fixedRandomBetween(20, 160);
        if (fixedRandomBetween(0, 1) == 0) {
            deltaHeading = -deltaHeading;
        }
        if (startedRandom.mSecSince() > 2000) {
            restartWander();
            wanderDistance = fixedRandomBetween(500, 1500);
        }
        break;

    case FOLLOW_WALL_LEFT:
    case FOLLOW_WALL_RIGHT: {
        bool left = currentState == FOLLOW_WALL_LEFT;
        double reading = left ? leftSonar : rightSonar;
        speed = FULL_SPEED;
        if (reading < 2 * FOLLOW_WALL_DISTANCE) {
            double output = updatePID(left ? 0 : 1, FOLLOW_WALL_DISTANCE - reading, reading);
            deltaHeading = left ? -output : output;
        } else {
            restartWander();
            wanderDistance = fixedRandomBetween(500, 1500);
        }
        if (frontSonar < OBSTACLE_DISTANCE + 1000) {
            currentState = OBSTACLE_INFRONT;
            speed = 0;
            deltaHeading = 0;
            obstacleLeft = leftSonar < rightSonar;
        }
        break;
    }
    }

    // A wall's derivative memory is forgotten when its FOLLOW episode ends.
    if (currentState != FOLLOW_WALL_LEFT) {
        primed[0] = false;
    }
    if (currentState != FOLLOW_WALL_RIGHT) {
        primed[1] = false;
    }

    desiredState.reset();
    desiredState.setVel(speed);
    desiredState.setDeltaHeading(deltaHeading);
    return &desiredState;
}
