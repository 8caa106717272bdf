// Places a robot in MobileSim at given poses and logs what its sonar reads there, for
// checking mjxbot's sonar against MobileSim's (`mjxbot mobilesim --probe`).
//
// usage: mobilesim_probe -mjxbotPoses FILE -mjxbotLog FILE [ARIA options]
//   FILE of poses: one "x_mm y_mm th_deg" line each (whole numbers, map frame).
// For each pose: SIM_SET_POSE, then wait until three SIM_STAT packets report that pose
// (the sonar of a packet is cast after the update that moved the robot), then log the
// true pose and the 24 simulated sonar ranges. The robot's motors stay off.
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
          myTask(this, &Prober::cycle) {}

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
        for (int i = 0; i < 24; i++) {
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
    ArFunctorC<Prober> myTask;
};

}  // namespace

int main(int argc, char **argv) {
    const char *posesPath = NULL;
    const char *logPath = NULL;
    std::vector<char *> ariaArgs(1, argv[0]);
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-mjxbotPoses") == 0 && i + 1 < argc) {
            posesPath = argv[++i];
        } else if (strcmp(argv[i], "-mjxbotLog") == 0 && i + 1 < argc) {
            logPath = argv[++i];
        } else {
            ariaArgs.push_back(argv[i]);
        }
    }
    if (posesPath == NULL || logPath == NULL) {
        fprintf(stderr, "usage: mobilesim_probe -mjxbotPoses FILE -mjxbotLog FILE "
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
        fprintf(stderr, "mobilesim_probe: no poses read, or the log cannot be written\n");
        return 2;
    }
    fprintf(out, "# mjxbot-mobilesim-probe 1\n# columns: x_mm y_mm th_deg");
    for (int i = 0; i < 24; i++) {
        fprintf(out, " sonar%d", i);
    }
    fprintf(out, "\n");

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
