// mjxbot's "laser" wall-follower for ARIA: the robust one (robustFollow.h) reading the
// robot's first laser instead of its sonar. Each side's wall is a least-squares line
// through the laser's readings around +-90 deg; the front is the shortest reading within
// +-20 deg. It is the C++ twin of mjxbot/controllers/laser.py, cycle for cycle
// (tests/test_laser_faithful.py). Units are ARIA's: mm, degrees, ms.
#ifndef MJXBOT_LASER_FOLLOW_H
#define MJXBOT_LASER_FOLLOW_H

#include "robustFollow.h"

class LaserFSM : public RobustFSM {
public:
    LaserFSM();

    // Per side (0 left, 1 right), this cycle: whether its line fits, and its slope.
    bool fitted[2];
    double fittedSlope[2];

protected:
    virtual void readSectors();
    virtual bool wallSlope(int side, double *slope) const;
    virtual bool mayFollow(int side) const;

private:
    double fitSide(ArLaser *laser, int side);
};

#endif  // MJXBOT_LASER_FOLLOW_H
