// A minimal stand-in for the parts of ARIA that mjxbot's controllers' C++ twins use, for
// `mjxbot parity` (parity_harness.cpp) and the tests' cycle-by-cycle comparisons: a twin
// compiled against it runs without a robot, on the cycles the harness feeds it. Written from
// the documented semantics of ARIA's classes; it is not ARIA. Units are ARIA's: mm, degrees,
// ms.
#ifndef MJXBOT_STANDIN_ARIA_H
#define MJXBOT_STANDIN_ARIA_H

#include <cmath>
#include <cstdio>  // the seed calls printf without including it
#include <list>
#include <vector>

// The seed declares `boolean obstacleLeft` (a Windows typedef that ARIA pulled in).
typedef bool boolean;

// ArMath's angle helpers.
class ArMath {
public:
    // The angle in (-180, 180]: 180 stays 180 and -180 becomes 180.
    static double fixAngle(double angle) {
        angle = std::fmod(angle, 360.0);  // exact, in (-360, 360)
        if (angle > 180.0) {
            angle -= 360.0;
        } else if (angle <= -180.0) {
            angle += 360.0;
        }
        return angle;
    }

    // Whether `angle` lies strictly inside the counter-clockwise sector from `startAngle` to
    // `endAngle`; the sector wraps through +-180 when start > end, and is empty when equal.
    static bool angleBetween(double angle, double startAngle, double endAngle) {
        angle = fixAngle(angle);
        startAngle = fixAngle(startAngle);
        endAngle = fixAngle(endAngle);
        if (startAngle < endAngle) {
            return angle > startAngle && angle < endAngle;
        }
        if (startAngle > endAngle) {
            return angle > startAngle || angle < endAngle;
        }
        return false;
    }
};

// ArTime on a clock that the harness sets (ms), instead of the wall clock.
class ArTime {
public:
    static long long &harnessNowMs() {
        static long long now = 0;
        return now;
    }
    ArTime() { setToNow(); }
    void setToNow() { myMs = harnessNowMs(); }
    long long mSecSince() const { return harnessNowMs() - myMs; }
    long long getMSec() const { return myMs; }

private:
    long long myMs;
};

// One sonar's reading: where the transducer sits on the robot (mm, deg) and its range.
class ArSensorReading {
public:
    ArSensorReading() : myX(0), myY(0), myTh(0), myRange(5000) {}  // ARIA's initial range
    double getSensorX() const { return myX; }
    double getSensorY() const { return myY; }
    double getSensorTh() const { return myTh; }
    int getRange() const { return myRange; }
    void setSensorPosition(double x, double y, double th) {
        myX = x;
        myY = y;
        myTh = th;
    }
    void setRange(int range) { myRange = range; }

private:
    double myX, myY, myTh;
    int myRange;
};

// A laser (ArLaser as a range device): where it sits on the robot (ARIA's parameter
// file's position, mm) and its latest scan, each reading's range (mm) and bearing (deg,
// getSensorTh()) in ARIA's order; the harness sets them.
class ArLaser {
public:
    ArLaser() : myX(0), myY(0) {}
    double getSensorPositionX() const { return myX; }
    double getSensorPositionY() const { return myY; }
    void setSensorPosition(double x, double y) {
        myX = x;
        myY = y;
    }
    void lockDevice() {}
    void unlockDevice() {}
    const std::list<ArSensorReading *> *getRawReadings() { return &myRaw; }
    // The scan's bearings, once: as many readings, every range ARIA's initial 0.
    void setBearings(const std::vector<double> &bearings) {
        myReadings.assign(bearings.size(), ArSensorReading());
        myRaw.clear();
        for (size_t i = 0; i < bearings.size(); i++) {
            myReadings[i].setSensorPosition(myX, myY, bearings[i]);
            myReadings[i].setRange(0);
            myRaw.push_back(&myReadings[i]);
        }
    }
    size_t getNumReadings() const { return myReadings.size(); }
    void setRange(size_t i, int range) { myReadings[i].setRange(range); }

private:
    double myX, myY;
    std::vector<ArSensorReading> myReadings;
    std::list<ArSensorReading *> myRaw;
};

// The robot: its sonar table (as ARIA reads it from the robot's parameter file; the
// harness sets it), each sonar's latest range, the odometric pose and the stall flags.
class ArRobot {
public:
    static const int MAX_SONAR = 64;

    ArRobot() : myNumSonar(0), myX(0), myY(0), myTh(0), myStalled(false), myLaser(NULL) {}

    // The robot's laser `number` (1: the first; NULL where it has none).
    ArLaser *findLaser(int number) const { return number == 1 ? myLaser : NULL; }
    void setLaser(ArLaser *laser) { myLaser = laser; }

    // Adds the next sonar of the table (x mm, y mm, heading deg, robot frame).
    bool addSonar(double x, double y, double th) {
        if (myNumSonar >= MAX_SONAR) {
            return false;
        }
        mySonar[myNumSonar++].setSensorPosition(x, y, th);
        return true;
    }

    int getNumSonar() const { return myNumSonar; }
    ArSensorReading *getSonarReading(int num) const {
        return num >= 0 && num < myNumSonar ? const_cast<ArSensorReading *>(&mySonar[num])
                                            : NULL;
    }
    int getSonarRange(int num) const { return mySonar[num].getRange(); }
    void setSonarRange(int num, int range) { mySonar[num].setRange(range); }

    // The range of the closest sonar mounted strictly inside the sector (the lowest index
    // wins ties), or -1 if no sonar is mounted inside it.
    int getClosestSonarRange(double startAngle, double endAngle) const {
        int closest = -1;
        for (int i = 0; i < myNumSonar; i++) {
            if (!ArMath::angleBetween(mySonar[i].getSensorTh(), startAngle, endAngle)) {
                continue;
            }
            if (closest == -1 || getSonarRange(i) < getSonarRange(closest)) {
                closest = i;
            }
        }
        return closest == -1 ? -1 : getSonarRange(closest);
    }

    // The stall flags of the robot's last packet (the harness sets both at once).
    bool isLeftMotorStalled() const { return myStalled; }
    bool isRightMotorStalled() const { return myStalled; }
    void setStalled(bool stalled) { myStalled = stalled; }

    double getX() const { return myX; }
    double getY() const { return myY; }
    double getTh() const { return myTh; }
    void setPose(double x, double y, double th) {
        myX = x;
        myY = y;
        myTh = th;
    }

private:
    ArSensorReading mySonar[MAX_SONAR];
    int myNumSonar;
    double myX, myY, myTh;
    bool myStalled;
    ArLaser *myLaser;
};

// Reads a sonar table from stdin into the robot: its count N, then N times x y th.
inline bool readSonarTable(ArRobot *robot) {
    int count = 0;
    if (scanf("%d", &count) != 1 || count < 0 || count > ArRobot::MAX_SONAR) {
        return false;
    }
    for (int i = 0; i < count; i++) {
        double x, y, th;
        if (scanf("%lf %lf %lf", &x, &y, &th) != 3 || !robot->addSonar(x, y, th)) {
            return false;
        }
    }
    return true;
}

// What an action asks of the robot this cycle.
class ArActionDesired {
public:
    static constexpr double NO_STRENGTH = 0.0;
    static constexpr double MIN_STRENGTH = .000001;
    static constexpr double MAX_STRENGTH = 1.0;

    ArActionDesired() { reset(); }
    void reset() {
        myVel = 0;
        myVelStrength = NO_STRENGTH;
        myDeltaHeading = 0;
        myDeltaHeadingStrength = NO_STRENGTH;
    }
    void setVel(double vel, double strength = MAX_STRENGTH) {
        myVel = vel;
        myVelStrength = strength;
    }
    void setDeltaHeading(double deltaHeading, double strength = MAX_STRENGTH) {
        myDeltaHeading = deltaHeading;
        myDeltaHeadingStrength = strength;
    }
    double getVel() const { return myVel; }
    double getVelStrength() const { return myVelStrength; }
    double getDeltaHeading() const { return myDeltaHeading; }
    double getDeltaHeadingStrength() const { return myDeltaHeadingStrength; }

private:
    double myVel, myVelStrength, myDeltaHeading, myDeltaHeadingStrength;
};

// The base class of actions: a name, and the robot it is attached to.
class ArAction {
public:
    explicit ArAction(const char *name, const char *description = "")
        : myRobot(NULL), myName(name), myDescription(description) {}
    virtual ~ArAction() {}
    virtual ArActionDesired *fire(ArActionDesired currentDesired) = 0;
    virtual void setRobot(ArRobot *robot) { myRobot = robot; }
    ArRobot *getRobot() const { return myRobot; }
    const char *getName() const { return myName; }
    const char *getDescription() const { return myDescription; }

protected:
    ArRobot *myRobot;

private:
    const char *myName;
    const char *myDescription;
};

#endif  // MJXBOT_STANDIN_ARIA_H
