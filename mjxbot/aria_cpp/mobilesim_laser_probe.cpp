// Places a robot in MobileSim at given poses and logs every reading of its laser there,
// as ARIA holds them, for checking mjxbot's laser against MobileSim's
// (`mjxbot.mobilesim.laser_probe`).
//
// usage: mobilesim_laser_probe -mjxbotPoses FILE -mjxbotLog FILE [-mjxbotRobot NAME]
//            [-mjxbotHeader "KEY: VALUE" ...] [ARIA options]
//   FILE of poses: one "x_mm y_mm th_deg" line each (whole numbers, map frame).
//   NAME: the robot model MobileSim was started with (its -r), for the log's header;
//   without it the header names the subtype MobileSim reported to ARIA. Each
//   -mjxbotHeader adds a "# KEY: VALUE" line to the header.
// The laser is connected as ARIA connects a robot's first laser to MobileSim
// (ArLaserConnector: its type and settings from the robot's parameter file, an
// ArSimulatedLaser that sends them to MobileSim). For each pose: SIM_SET_POSE, then wait
// until three SIM_STAT packets report that pose, then take the second complete scan ARIA
// receives after that (MobileSim casts a scan at each update and sends the latest after
// each robot packet, so the first may still be the old pose's): every range of
// getRawReadings() in mm, in ARIA's order, and whether it equals the scan before it (with
// the laser's noise off, two scans at one pose are the same). The robot's motors stay off.
//
// Log format 1: "# mjxbot-mobilesim-laser-probe 1", "# robot: NAME readings: N", "# aria:
// type TYPE subtype SUBTYPE laser LASER", "# laser: max_range MM", the header lines
// given, "# bearings: B0 .. B{N-1}" (each reading's getSensorTh(), degrees, the same at
// every pose), "# columns: x_mm y_mm th_deg same range0 .. range{N-1}", then one line of
// N + 4 whole numbers per pose.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <list>
#include <string>
#include <vector>

#include <Aria.h>

#include "mjxbot_sim.h"

namespace {

struct Pose {
    int x, y, th;
};

class LaserProber {
public:
    LaserProber(ArRobot *robot, ArLaser *laser, mjxbot::SimStat *sim,
                const std::vector<Pose> &poses, FILE *out)
        : myRobot(robot), myLaser(laser), mySim(sim), myPoses(poses), myOut(out), myNext(0),
          mySettled(-1), myScans(0), myMark(-1), myStarted(false),
          myTask(this, &LaserProber::cycle),
          myScanTask(this, &LaserProber::gotScan) {
        laser->addReadingCB(&myScanTask);
    }

    ArFunctor *task() { return &myTask; }
    // Lets the poses begin (once the log's header is written; with the robot locked).
    void start() { myStarted = true; }
    bool done() const { return myNext >= myPoses.size(); }
    // The bearings of the last scan (ARIA's labels).
    const std::vector<double> &bearings() const { return myBearings; }
    long scans() const { return myScans; }

private:
    // Runs in the robot's thread with the laser locked, once per complete scan.
    void gotScan() {
        const std::list<ArSensorReading *> *raw = myLaser->getRawReadings();
        myPrevious = myLast;
        myLast.clear();
        myBearings.clear();
        for (std::list<ArSensorReading *>::const_iterator it = raw->begin();
             it != raw->end(); ++it) {
            myLast.push_back((*it)->getRange());
            myBearings.push_back((*it)->getSensorTh());
        }
        myScans++;
    }

    void cycle() {
        if (!myStarted) {
            return;
        }
        if (done()) {
            myRobot->stopRunning();
            return;
        }
        const Pose &pose = myPoses[myNext];
        if (mySettled < 0) {
            mySim->setTruePose(pose.x, pose.y, pose.th);
            mySettled = 0;
            myMark = -1;
            return;
        }
        // The true pose comes back truncated to whole mm.
        bool there = mySim->count > 0 && abs(mySim->x - pose.x) <= 1 &&
                     abs(mySim->y - pose.y) <= 1 &&
                     ((mySim->th - pose.th) % 360 + 360) % 360 == 0;
        if (myMark < 0) {
            mySettled = there ? mySettled + 1 : 0;
            if (mySettled >= 3) {
                myMark = myScans;
            }
            return;
        }
        if (myScans < myMark + 2) {
            return;
        }
        myLaser->lockDevice();
        int same = myLast == myPrevious ? 1 : 0;
        fprintf(myOut, "%d %d %d %d", pose.x, pose.y, pose.th, same);
        for (size_t i = 0; i < myLast.size(); i++) {
            fprintf(myOut, " %u", myLast[i]);
        }
        myLaser->unlockDevice();
        fprintf(myOut, "\n");
        fflush(myOut);
        myNext++;
        mySettled = -1;
    }

    ArRobot *myRobot;
    ArLaser *myLaser;
    mjxbot::SimStat *mySim;
    std::vector<Pose> myPoses;
    FILE *myOut;
    size_t myNext;
    int mySettled;
    long myScans;
    long myMark;  // scans received when the pose was confirmed (-1: not yet)
    bool myStarted;
    std::vector<unsigned int> myLast, myPrevious;
    std::vector<double> myBearings;
    ArFunctorC<LaserProber> myTask;
    ArFunctorC<LaserProber> myScanTask;
};

}  // namespace

int main(int argc, char **argv) {
    const char *posesPath = NULL;
    const char *logPath = NULL;
    const char *robotName = NULL;
    std::vector<std::string> notes;
    std::vector<char *> ariaArgs(1, argv[0]);
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-mjxbotPoses") == 0 && i + 1 < argc) {
            posesPath = argv[++i];
        } else if (strcmp(argv[i], "-mjxbotLog") == 0 && i + 1 < argc) {
            logPath = argv[++i];
        } else if (strcmp(argv[i], "-mjxbotRobot") == 0 && i + 1 < argc) {
            robotName = argv[++i];
        } else if (strcmp(argv[i], "-mjxbotHeader") == 0 && i + 1 < argc) {
            notes.push_back(argv[++i]);
        } else {
            ariaArgs.push_back(argv[i]);
        }
    }
    if (posesPath == NULL || logPath == NULL) {
        fprintf(stderr, "usage: mobilesim_laser_probe -mjxbotPoses FILE -mjxbotLog FILE "
                        "[-mjxbotRobot NAME] [-mjxbotHeader \"KEY: VALUE\" ...] "
                        "[ARIA options]\n");
        return 2;
    }
    std::vector<Pose> poses;
    FILE *in = fopen(posesPath, "r");
    Pose pose;
    while (in != NULL && fscanf(in, "%d %d %d", &pose.x, &pose.y, &pose.th) == 3) {
        poses.push_back(pose);
    }
    if (in != NULL) {
        fclose(in);
    }
    FILE *out = fopen(logPath, "w");
    if (poses.empty() || out == NULL) {
        fprintf(stderr, "mobilesim_laser_probe: no poses read, or the log cannot be written\n");
        return 2;
    }
    Aria::init();
    int ariaArgc = static_cast<int>(ariaArgs.size());
    ariaArgs.push_back(NULL);
    ArArgumentParser parser(&ariaArgc, ariaArgs.data());
    parser.loadDefaultArguments();
    ArRobot robot;
    ArRobotConnector robotConnector(&parser, &robot);
    ArLaserConnector laserConnector(&parser, &robot, &robotConnector);
    if (!robotConnector.connectRobot()) {
        fprintf(stderr, "mobilesim_laser_probe: could not connect to the robot\n");
        Aria::exit(3);
    }
    if (!Aria::parseArgs()) {
        fprintf(stderr, "mobilesim_laser_probe: ARIA did not take its options\n");
        Aria::exit(3);
    }
    mjxbot::SimStat sim(&robot);
    // ArSimulatedLaser waits for MobileSim's first scan, which only a running robot reads.
    robot.runAsync(true);
    if (!laserConnector.connectLasers()) {
        fprintf(stderr, "mobilesim_laser_probe: could not connect the laser\n");
        Aria::exit(5);
    }
    ArLaser *laser = robot.findLaser(1);
    if (laser == NULL) {
        fprintf(stderr, "mobilesim_laser_probe: the robot has no laser 1\n");
        Aria::exit(5);
    }
    robot.lock();
    laser->lockDevice();
    LaserProber prober(&robot, laser, &sim, poses, out);
    laser->unlockDevice();
    sim.requestEveryCycle();
    robot.addUserTask("mjxbotLaserProbe", 20, prober.task());
    robot.unlock();
    // The header needs the first scan: its size and bearings are ARIA's, set at connect.
    while (true) {
        laser->lockDevice();
        bool ready = prober.scans() > 0;
        std::vector<double> bearings = prober.bearings();
        laser->unlockDevice();
        if (ready) {
            robot.lock();
            fprintf(out, "# mjxbot-mobilesim-laser-probe 1\n# robot: %s readings: %zu\n",
                    robotName != NULL ? robotName : robot.getRobotSubType(), bearings.size());
            fprintf(out, "# aria: type %s subtype %s laser %s\n# laser: max_range %u\n",
                    robot.getRobotType(), robot.getRobotSubType(), laser->getName(),
                    laser->getMaxRange());
            for (size_t i = 0; i < notes.size(); i++) {
                fprintf(out, "# %s\n", notes[i].c_str());
            }
            fprintf(out, "# bearings:");
            for (size_t i = 0; i < bearings.size(); i++) {
                fprintf(out, " %.6f", bearings[i]);
            }
            fprintf(out, "\n# columns: x_mm y_mm th_deg same");
            for (size_t i = 0; i < bearings.size(); i++) {
                fprintf(out, " range%zu", i);
            }
            fprintf(out, "\n");
            fflush(out);
            prober.start();
            robot.unlock();
            break;
        }
        ArUtil::sleep(20);
    }
    robot.waitForRunExit();
    fclose(out);
    Aria::exit(prober.done() ? 0 : 4);
    return 0;
}
