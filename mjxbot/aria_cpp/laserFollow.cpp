// mjxbot's "laser" wall-follower (see laserFollow.h). Compiled against ARIA (or the test
// stand-in) with seedFsm.cpp and robustFollow.cpp. Its parameters are the robust
// controller's; an `mjxbot export` header named by -DMJXBOT_GAINS_HEADER="file" at
// compile time replaces their defaults, and setParameter() at run time.
#include <cmath>
#include <list>

#include <Aria.h>

#include "laserFollow.h"

namespace {

const double SIDE_WINDOW_DEG = 30;  // a side's readings: bearings within this of +-90 deg
const double FIT_RANGE_MM = 2000;  // longer readings are left out of the fit
const double MIN_POINTS = 5;  // a side's line needs at least this many readings,
const double MIN_SPREAD_MM = 100;  // spread over this much along the heading (std),
const double MAX_RESIDUAL_MM = 30;  // within this of the line (rms)
const double FRONT_DEG = 20;  // the front: bearings within this of the heading
const double RAD_PER_DEG = 3.14159265358979323846 / 180.0;

}  // namespace

LaserFSM::LaserFSM() : RobustFSM("LaserFSM") {
    for (int side = 0; side < 2; side++) {
        fitted[side] = false;
        fittedSlope[side] = 0;
    }
}

// The side's reading: the distance from the side sonar's mount (the robot's centre on a
// robot without one) to the line fitted through the side's readings, the right side
// mirrored onto the left; where no line fits, the least distance of the side's readings
// beside that mount.
double LaserFSM::fitSide(ArLaser *laser, int side) {
    const std::list<ArSensorReading *> *raw = laser->getRawReadings();
    double mirror = side == 0 ? 1.0 : -1.0;
    double lx = laser->getSensorPositionX(), ly = laser->getSensorPositionY() * mirror;
    double px = 0, py = 0;
    if (sideSonar[side] >= 0) {
        const ArSensorReading *unit = myRobot->getSonarReading(sideSonar[side]);
        px = unit->getSensorX();
        py = unit->getSensorY() * mirror;
    }
    double n = 0, sumX = 0, sumY = 0, nearest = HUGE_VAL;
    std::list<ArSensorReading *>::const_iterator it;
    for (it = raw->begin(); it != raw->end(); ++it) {
        double bearing = (*it)->getSensorTh() * mirror;
        double r = (*it)->getRange();
        if (fabs(bearing - 90) > SIDE_WINDOW_DEG) {
            continue;
        }
        double beside = ly + r * sin(bearing * RAD_PER_DEG) - py;
        nearest = beside < nearest ? beside : nearest;
        if (r < FIT_RANGE_MM) {
            n += 1;
            sumX += lx + r * cos(bearing * RAD_PER_DEG);
            sumY += ly + r * sin(bearing * RAD_PER_DEG);
        }
    }
    double safeN = n > 1 ? n : 1;
    double mx = sumX / safeN, my = sumY / safeN;
    double sxx = 0, sxy = 0, syy = 0;
    for (it = raw->begin(); it != raw->end(); ++it) {
        double bearing = (*it)->getSensorTh() * mirror;
        double r = (*it)->getRange();
        if (fabs(bearing - 90) > SIDE_WINDOW_DEG || r >= FIT_RANGE_MM) {
            continue;
        }
        double dx = lx + r * cos(bearing * RAD_PER_DEG) - mx;
        double dy = ly + r * sin(bearing * RAD_PER_DEG) - my;
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    double b = sxy / (sxx > 1e-9 ? sxx : 1e-9);
    double a = my - b * mx;
    double norm = sqrt(1 + b * b);
    double residual = (syy - b * sxy > 0 ? syy - b * sxy : 0) / safeN;
    fitted[side] = n >= MIN_POINTS && sxx >= MIN_SPREAD_MM * MIN_SPREAD_MM * n &&
                   residual <= MAX_RESIDUAL_MM * MAX_RESIDUAL_MM &&
                   fabs(b) < tan(60 * RAD_PER_DEG) && a > 0;
    fittedSlope[side] = b / norm;
    return fitted[side] ? (a + b * px - py) / norm : nearest;
}

// The sides' lines and the front from the laser's latest scan.
void LaserFSM::readSectors() {
    if (!sonarsFound) {
        findSonars();
    }
    ArLaser *laser = myRobot->findLaser(1);
    laser->lockDevice();
    leftSonar = fitSide(laser, 0);
    rightSonar = fitSide(laser, 1);
    frontSonar = HUGE_VAL;
    const std::list<ArSensorReading *> *raw = laser->getRawReadings();
    for (std::list<ArSensorReading *>::const_iterator it = raw->begin(); it != raw->end();
         ++it) {
        if (fabs((*it)->getSensorTh()) <= FRONT_DEG && (*it)->getRange() < frontSonar) {
            frontSonar = (*it)->getRange();
        }
    }
    laser->unlockDevice();
}

bool LaserFSM::wallSlope(int side, double *slope) const {
    *slope = fittedSlope[side];
    return fitted[side];
}

// A wall found on one side may be followed once its line fits within entryMm.
bool LaserFSM::mayFollow(int side) const {
    double reading = side == 0 ? leftSonar : rightSonar;
    return fitted[side] && reading <= entryMm;
}
