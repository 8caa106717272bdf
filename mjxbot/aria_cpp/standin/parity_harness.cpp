// Drives a controller's C++ twin (twin.h), compiled against the ARIA stand-in (Aria.h
// here), one cycle per input line, for `mjxbot parity` (mjxbot/parity.py). Usage:
//   parity_harness SRAND [NAME=VALUE]...
// glibc's srand(SRAND) before the twin's constructor, then the parameters given. Writes
// "P <name=value of every parameter>" at once. Then reads stdin: a line per fixed field
// ("sonar N x y th ...": the robot's sonar table; for a twin that reads the laser,
// "laser_deg N b0 b1 ...": its readings' bearings, and "laser_xy_mm 2 X Y": its mount),
// then a line per cycle of named observation fields ("sonar_mm r0 r1 ... x_mm X y_mm Y
// th_deg TH time_ms T stalled 0|1", and "laser_mm r0 r1 ..." with a laser); after each cycle
// writes "R <state> <vel> <deltaHeading> <left> <right> <front>" and the values of the
// twin's printState. The twin's own printing goes to stderr, so stdout holds only these
// lines. A field or table the stand-in does not know is an error (exit 2).
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "Aria.h"
#include "twin.h"

namespace {

int fail(const std::string &why) {
    fprintf(stderr, "parity_harness: %s\n", why.c_str());
    return 2;
}

bool isFixed(const std::string &name) {
    return name == "sonar" || name == "laser_deg" || name == "laser_xy_mm";
}

// The robot's laser as a fixed field's line sets it: its bearings, or its mount (each
// reading's position follows the mount).
bool readLaser(const std::string &name, std::istringstream &in, ArRobot *robot,
               ArLaser *laser, std::vector<double> *bearings) {
    int count = 0;
    in >> count;
    std::vector<double> values(count > 0 ? count : 0);
    for (size_t i = 0; i < values.size(); i++) {
        in >> values[i];
    }
    if (!in || count < 1 || (name == "laser_xy_mm" && count != 2)) {
        return false;
    }
    if (name == "laser_deg") {
        *bearings = values;
    } else {
        laser->setSensorPosition(values[0], values[1]);
    }
    laser->setBearings(*bearings);
    robot->setLaser(laser);
    return true;
}

// A fixed field's line: "sonar N" then x y th of each transducer, or the laser's.
bool readFixed(const std::string &name, std::istringstream &in, ArRobot *robot,
               ArLaser *laser, std::vector<double> *bearings) {
    if (name != "sonar") {
        return readLaser(name, in, robot, laser, bearings);
    }
    int count = 0;
    in >> count;
    for (int i = 0; i < count; i++) {
        double x, y, th;
        if (!(in >> x >> y >> th) || !robot->addSonar(x, y, th)) {
            return false;
        }
    }
    return static_cast<bool>(in);
}

// One named field of a cycle into the robot, its clock or its pose.
bool readField(const std::string &name, std::istringstream &in, ArRobot *robot,
               double pose[3]) {
    if (name == "sonar_mm") {
        for (int i = 0; i < robot->getNumSonar(); i++) {
            int range;
            if (!(in >> range)) {
                return false;
            }
            robot->setSonarRange(i, range);
        }
        return true;
    }
    ArLaser *laser = robot->findLaser(1);
    if (name == "laser_mm" && laser != NULL) {
        for (size_t i = 0; i < laser->getNumReadings(); i++) {
            int range;
            if (!(in >> range)) {
                return false;
            }
            laser->setRange(i, range);
        }
        return true;
    }
    const char *poseNames[3] = {"x_mm", "y_mm", "th_deg"};
    for (int k = 0; k < 3; k++) {
        if (name == poseNames[k]) {
            return static_cast<bool>(in >> pose[k]);
        }
    }
    if (name == "time_ms") {
        return static_cast<bool>(in >> ArTime::harnessNowMs());
    }
    if (name == "stalled") {
        int stalled;
        in >> stalled;
        robot->setStalled(stalled != 0);
        return static_cast<bool>(in);
    }
    return false;
}

}  // namespace

int main(int argc, char **argv) {
    if (argc < 2) {
        return fail("usage: parity_harness SRAND [NAME=VALUE]...");
    }
    // The results on the real stdout; whatever the twin prints, on stderr.
    FILE *out = fdopen(dup(STDOUT_FILENO), "w");
    if (out == NULL || dup2(STDERR_FILENO, STDOUT_FILENO) < 0) {
        return fail("cannot set up its output");
    }
    srand(static_cast<unsigned>(strtoul(argv[1], NULL, 10)));
    ArRobot robot;
    ArLaser laser;  // the robot's, once a laser_deg line gives its bearings
    std::vector<double> bearings;
    Controller fsm;  // its constructor: its parameters and its first draws
    mjxbot::applyGainsHeader();
    fsm.setRobot(&robot);
    for (int k = 2; k < argc; k++) {
        char name[64];
        double value;
        if (sscanf(argv[k], "%63[^=]=%lf", name, &value) != 2 ||
            !mjxbot::setParameter(&fsm, name, value)) {
            return fail(std::string("unknown parameter or bad value '") + argv[k] + "'");
        }
    }
    fprintf(out, "P ");
    mjxbot::printParameters(&fsm, out);
    fprintf(out, "\n");
    fflush(out);

    std::string line;
    for (long cycle = 0; std::getline(std::cin, line);) {
        std::istringstream in(line);
        std::string name;
        in >> name;
        if (name.empty()) {
            continue;
        }
        if (isFixed(name)) {
            if (!readFixed(name, in, &robot, &laser, &bearings)) {
                return fail("a bad " + name + " line");
            }
            continue;
        }
        double pose[3] = {robot.getX(), robot.getY(), robot.getTh()};
        do {
            if (!readField(name, in, &robot, pose)) {
                return fail("cycle " + std::to_string(cycle) + ": the ARIA stand-in has no "
                            "field '" + name + "', or its values are incomplete");
            }
        } while (in >> name);
        robot.setPose(pose[0], pose[1], pose[2]);
        ArActionDesired *desired = fsm.fire(ArActionDesired());
        fprintf(out, "R %d %.17g %.17g %.17g %.17g %.17g", static_cast<int>(fsm.currentState),
                desired->getVel(), desired->getDeltaHeading(), fsm.leftSonar, fsm.rightSonar,
                fsm.frontSonar);
        mjxbot::printState(&fsm, out);
        fprintf(out, "\n");
        cycle++;
    }
    fflush(out);
    return 0;
}
