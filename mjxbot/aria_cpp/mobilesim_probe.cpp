// Places a robot in MobileSim at given poses and logs what its sonar reads there, for
// checking mjxbot's sonar against MobileSim's (`mjxbot mobilesim --probe`).
//
// usage: mobilesim_probe -mjxbotPoses FILE -mjxbotLog FILE [-mjxbotRobot NAME]
//            [ARIA options]
//   FILE of poses: one "x_mm y_mm th_deg" line each (whole numbers, map frame).
//   NAME: the robot model MobileSim was started with (its -r), for the log's header;
//   without it the header names the subtype MobileSim reported to ARIA.
// For each pose: SIM_SET_POSE, then wait until three SIM_STAT packets report that pose
// (the sonar of a packet is cast after the update that moved the robot), then log the
// true pose and every sonar range ARIA holds (getNumSonar(), from the robot's parameter
// file: a transducer MobileSim does not simulate keeps ARIA's initial 5000, as sonars
// 24-31 of the PeopleBot do). The robot's motors stay off.
//
// Log format 2: "# mjxbot-mobilesim-probe 2", "# robot: NAME sonars: N", "# aria: type
// TYPE subtype SUBTYPE", "# columns: x_mm y_mm th_deg sonar0 .. sonar{N-1}", then one
// line of N + 3 whole numbers per pose. (Format 1 had no robot or aria line and always 24
// sonars.)
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <Aria.h>

#include "mjxbot_sim.h"

namespace {

struct Pose {
    int x, y, th;
};

class Prober {
public:
    Prober(ArRobot *robot, mjxbot::SimStat *sim, const std::vector<Pose> &poses, FILE *out)
        : myRobot(robot), mySim(sim), myPoses(poses), myOut(out), myNext(0), mySettled(-1),
          mySonars(robot->getNumSonar()), myTask(this, &Prober::cycle) {}

    ArFunctor *task() { return &myTask; }
    bool done() const { return myNext >= myPoses.size(); }

private:
    void cycle() {
        if (done()) {
            myRobot->stopRunning();
            return;
        }
        const Pose &pose = myPoses[myNext];
        // The true pose comes back truncated to whole mm.
        bool there = mySim->count > 0 && abs(mySim->x - pose.x) <= 1 &&
                     abs(mySim->y - pose.y) <= 1 &&
                     ((mySim->th - pose.th) % 360 + 360) % 360 == 0;
        if (mySettled < 0) {
            mySim->setTruePose(pose.x, pose.y, pose.th);
            mySettled = 0;
            return;
        }
        mySettled = there ? mySettled + 1 : 0;
        if (mySettled < 3) {
            return;
        }
        fprintf(myOut, "%d %d %d", pose.x, pose.y, pose.th);
        for (int i = 0; i < mySonars; i++) {
            fprintf(myOut, " %d", myRobot->getSonarRange(i));
        }
        fprintf(myOut, "\n");
        fflush(myOut);
        myNext++;
        mySettled = -1;
    }

    ArRobot *myRobot;
    mjxbot::SimStat *mySim;
    std::vector<Pose> myPoses;
    FILE *myOut;
    size_t myNext;
    int mySettled;
    int mySonars;
    ArFunctorC<Prober> myTask;
};

}  // namespace

int main(int argc, char **argv) {
    const char *posesPath = NULL;
    const char *logPath = NULL;
    const char *robotName = NULL;
    std::vector<char *> ariaArgs(1, argv[0]);
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-mjxbotPoses") == 0 && i + 1 < argc) {
            posesPath = argv[++i];
        } else if (strcmp(argv[i], "-mjxbotLog") == 0 && i + 1 < argc) {
            logPath = argv[++i];
        } else if (strcmp(argv[i], "-mjxbotRobot") == 0 && i + 1 < argc) {
            robotName = argv[++i];
        } else {
            ariaArgs.push_back(argv[i]);
        }
    }
    if (posesPath == NULL || logPath == NULL) {
        fprintf(stderr, "usage: mobilesim_probe -mjxbotPoses FILE -mjxbotLog FILE "
                        "[-mjxbotRobot NAME] [ARIA options]\n");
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
        fprintf(stderr, "mobilesim_probe: no poses read, or the log cannot be written\n");
        return 2;
    }
    Aria::init();
    int ariaArgc = static_cast<int>(ariaArgs.size());
    ariaArgs.push_back(NULL);
    ArArgumentParser parser(&ariaArgc, ariaArgs.data());
    parser.loadDefaultArguments();
    ArRobot robot;
    ArSonarDevice sonar;
    robot.addRangeDevice(&sonar);
    ArRobotConnector connector(&parser, &robot);
    if (!connector.connectRobot()) {
        fprintf(stderr, "mobilesim_probe: could not connect to the robot\n");
        Aria::exit(3);
    }
    // The header needs the connection: the sonar count comes with the parameter file.
    robot.lock();
    int sonars = robot.getNumSonar();
    fprintf(out, "# mjxbot-mobilesim-probe 2\n# robot: %s sonars: %d\n",
            robotName != NULL ? robotName : robot.getRobotSubType(), sonars);
    fprintf(out, "# aria: type %s subtype %s\n# columns: x_mm y_mm th_deg",
            robot.getRobotType(), robot.getRobotSubType());
    for (int i = 0; i < sonars; i++) {
        fprintf(out, " sonar%d", i);
    }
    fprintf(out, "\n");
    fflush(out);
    robot.unlock();
    mjxbot::SimStat sim(&robot);
    Prober prober(&robot, &sim, poses, out);
    robot.lock();
    sim.requestEveryCycle();
    robot.addUserTask("mjxbotProbe", 20, prober.task());
    robot.unlock();
    robot.run(true);
    fclose(out);
    Aria::exit(prober.done() ? 0 : 4);
    return 0;
}
