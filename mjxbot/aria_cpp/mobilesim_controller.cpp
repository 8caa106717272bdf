// A controller's C++ twin (twin.h: the report's wanderAndAvoid.cpp compiled unchanged,
// mjxbot's fixedFollow.cpp, robustFollow.cpp or laserFollow.cpp, or a user's own),
// connected to a robot or MobileSim, with the standard ARIA main() the report leaves out
// and a task that logs every cycle for `mjxbot mobilesim`. A twin compiled with
// -DMJXBOT_LASER reads the robot's first laser, connected as ARIA's ArLaserConnector
// connects it.
//
// usage: mobilesim_controller -mjxbotLog FILE -mjxbotCycles N [-mjxbotSrand S]
//            [-mjxbotParam NAME VALUE]... [-mjxbotHeader TEXT]... [ARIA options]
//   e.g. ARIA options -rh localhost -rrtp 8101 for MobileSim on port 8101.
// Parameters (mjxbot's names: p i d i_min i_max for the seed): the controller's own (its
// constructor), then those of the header named by -DMJXBOT_GAINS_HEADER at compile time
// (an `mjxbot export` header), then -mjxbotParam. Without -mjxbotSrand, rand() keeps its
// default seed, as in the report.
//
// The log is text: '#' lines (format, parameters, the robot ARIA connected to, the
// -mjxbotHeader texts, the columns), one line per cycle, and "# end" after the last cycle. A cycle line is written by a user
// task, after the action handler and the state reflector, so it holds this cycle's sonar
// and odometry, the FSM's state after fire(), its sector readings, its command and the
// range of every transducer of ARIA's sonar table for the robot.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <Aria.h>

#include "mjxbot_sim.h"
#include "twin.h"

namespace {

using mjxbot::printParameters;
using mjxbot::setParameter;

class CycleLog {
public:
    CycleLog(ArRobot *robot, Controller *fsm, mjxbot::SimStat *sim, FILE *out, long cycles)
        : myRobot(robot), myFsm(fsm), mySim(sim), myOut(out), myCycles(cycles), myCount(0),
          myTask(this, &CycleLog::cycle) {}

    ArFunctor *task() { return &myTask; }
    long count() const { return myCount; }

    void header(const std::vector<std::string> &notes) {
        fprintf(myOut, "# mjxbot-mobilesim-log 2\n");
        fprintf(myOut, "# gains: ");
        printParameters(myFsm, myOut);
        fprintf(myOut, "\n");
        fprintf(myOut, "# subtype: %s\n", myRobot->getRobotSubType());
        for (const std::string &note : notes) {
            fprintf(myOut, "# %s\n", note.c_str());
        }
        fprintf(myOut, "# columns: cycle t_ms odom_x odom_y odom_th true_x true_y true_th "
                       "sim_stats state left right front speed delta_heading vel rot_vel "
                       "stall_left stall_right");
        for (int i = 0; i < myRobot->getNumSonar(); i++) {
            fprintf(myOut, " sonar%d", i);
        }
        fprintf(myOut, "\n");
        fflush(myOut);
    }

    void end() {
        fprintf(myOut, "# end: %ld cycles\n", myCount);
        fflush(myOut);
    }

private:
    void cycle() {
        if (myCount == 0) {
            myStart.setToNow();
        }
        fprintf(myOut, "%ld %lld %.3f %.3f %.4f %d %d %d %ld %d %.0f %.0f %.0f %d %.6g %.1f %.2f %d %d",
                myCount, static_cast<long long>(myStart.mSecSince()), myRobot->getX(),
                myRobot->getY(), myRobot->getTh(), mySim->x, mySim->y, mySim->th,
                mySim->count, static_cast<int>(myFsm->currentState), myFsm->leftSonar,
                myFsm->rightSonar, myFsm->frontSonar, myFsm->speed, myFsm->deltaHeading,
                myRobot->getVel(), myRobot->getRotVel(),
                myRobot->isLeftMotorStalled() ? 1 : 0, myRobot->isRightMotorStalled() ? 1 : 0);
        for (int i = 0; i < myRobot->getNumSonar(); i++) {
            fprintf(myOut, " %d", myRobot->getSonarRange(i));
        }
        fprintf(myOut, "\n");
        myCount++;
        if (myCount % 10 == 0) {
            fflush(myOut);  // lets `mjxbot mobilesim` follow the run
        }
        if (myCount >= myCycles) {
            myRobot->stopRunning();
        }
    }

    ArRobot *myRobot;
    Controller *myFsm;
    mjxbot::SimStat *mySim;
    FILE *myOut;
    long myCycles;
    long myCount;
    ArTime myStart;
    ArFunctorC<CycleLog> myTask;
};

void usage(const char *why) {
    fprintf(stderr, "mobilesim_controller: %s\nusage: mobilesim_controller -mjxbotLog FILE "
                    "-mjxbotCycles N [-mjxbotSrand S] [-mjxbotParam NAME VALUE]... "
                    "[-mjxbotHeader TEXT]... [ARIA options]\n", why);
    exit(2);
}

}  // namespace

int main(int argc, char **argv) {
    const char *logPath = NULL;
    long cycles = 0;
    bool haveSrand = false;
    unsigned int srandSeed = 1;
    std::vector<std::pair<std::string, double> > params;
    std::vector<std::string> notes;
    std::vector<char *> ariaArgs(1, argv[0]);
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        if (strcmp(arg, "-mjxbotLog") == 0 && i + 1 < argc) {
            logPath = argv[++i];
        } else if (strcmp(arg, "-mjxbotCycles") == 0 && i + 1 < argc) {
            cycles = atol(argv[++i]);
        } else if (strcmp(arg, "-mjxbotSrand") == 0 && i + 1 < argc) {
            haveSrand = true;
            srandSeed = static_cast<unsigned int>(strtoul(argv[++i], NULL, 10));
        } else if (strcmp(arg, "-mjxbotParam") == 0 && i + 2 < argc) {
            const char *name = argv[++i];
            params.push_back(std::make_pair(std::string(name), atof(argv[++i])));
        } else if (strcmp(arg, "-mjxbotHeader") == 0 && i + 1 < argc) {
            notes.push_back(argv[++i]);
        } else if (strncmp(arg, "-mjxbot", 7) == 0) {
            usage("unknown option or missing value");
        } else {
            ariaArgs.push_back(argv[i]);
        }
    }
    if (logPath == NULL || cycles < 1) {
        usage("-mjxbotLog and a positive -mjxbotCycles are required");
    }
    FILE *out = fopen(logPath, "w");
    if (out == NULL) {
        usage("cannot open the log file");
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
#ifdef MJXBOT_LASER
    ArLaserConnector laserConnector(&parser, &robot, &connector);
#endif
    if (!connector.connectRobot()) {
        fprintf(stderr, "mobilesim_controller: could not connect to the robot\n");
        Aria::exit(3);
    }
    if (!Aria::parseArgs() || !parser.checkHelpAndWarnUnparsed()) {
        Aria::exit(2);
    }
#ifdef MJXBOT_LASER
    // ArSimulatedLaser waits for MobileSim's first scan, which only a running robot reads.
    robot.runAsync(true);
    if (!laserConnector.connectLasers() || robot.findLaser(1) == NULL) {
        fprintf(stderr, "mobilesim_controller: could not connect the robot's laser\n");
        Aria::exit(5);
    }
#endif

    if (haveSrand) {
        srand(srandSeed);
    }
    Controller fsm;  // its constructor: its parameters and the first wander distance
    mjxbot::applyGainsHeader();
    for (size_t k = 0; k < params.size(); k++) {
        if (!setParameter(&fsm, params[k].first.c_str(), params[k].second)) {
            usage(("unknown parameter " + params[k].first).c_str());
        }
    }

    mjxbot::SimStat sim(&robot);
    CycleLog log(&robot, &fsm, &sim, out, cycles);
    log.header(notes);
    robot.lock();
    sim.requestEveryCycle();
    robot.addAction(&fsm, 50);
    robot.addUserTask("mjxbotCycleLog", 20, log.task());
    robot.enableMotors();
    robot.unlock();
#ifdef MJXBOT_LASER
    robot.waitForRunExit();  // after the last cycle, or when the connection is lost
#else
    robot.run(true);  // returns after the last cycle, or when the connection is lost
#endif
    log.end();
    fclose(out);
    Aria::exit(log.count() >= cycles ? 0 : 4);
    return 0;
}
