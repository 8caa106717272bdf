// What mjxbot's MobileSim programs share: MobileSim's true pose (its SIM_STAT packet), the
// command that places the robot (SIM_SET_POSE), and the log's number formats.
//
// The SIM_STAT packet (MobileSim 0.9.8, EmulatePioneer::sendSIMSTAT): two empty strings,
// uint32 flags, three uint16 time intervals (ms), the true pose as int32 x, y, z (mm,
// truncated) and th (whole degrees), four int32 GPS fields (zero without a georeferenced
// map), then the odometry error as three int32 (x 10e6). The command numbers are written
// out because older ARIA releases do not name them.
#ifndef MJXBOT_SIM_H
#define MJXBOT_SIM_H

#include <Aria.h>

namespace mjxbot {

const int SIM_SET_POSE_COMMAND = 224;
const int SIM_STAT_COMMAND = 237;
const int SIM_STAT_PACKET = 0x62;

class SimStat {
public:
    explicit SimStat(ArRobot *robot)
        : count(0), x(0), y(0), th(0), odomErrorX(0), odomErrorY(0), odomErrorTh(0),
          myRobot(robot), myHandler(this, &SimStat::handle) {
        robot->addPacketHandler(&myHandler);
    }

    // Asks MobileSim for a SIM_STAT packet before every SIP.
    void requestEveryCycle() { myRobot->comInt(SIM_STAT_COMMAND, 2); }

    // Moves the robot in the simulator (its odometry is not changed).
    void setTruePose(int xMm, int yMm, int thDeg) {
        ArRobotPacket pkt;
        pkt.setID(SIM_SET_POSE_COMMAND);
        pkt.uByteToBuf(0);
        pkt.byte4ToBuf(xMm);
        pkt.byte4ToBuf(yMm);
        pkt.byte4ToBuf(thDeg);
        pkt.finalizePacket();
        myRobot->getDeviceConnection()->write(pkt.getBuf(), pkt.getLength());
    }

    long count;  // SIM_STAT packets received
    int x, y, th;  // true pose, mm and degrees, map frame
    double odomErrorX, odomErrorY, odomErrorTh;

private:
    bool handle(ArRobotPacket *pkt) {
        if (pkt->getID() != SIM_STAT_PACKET) {
            return false;
        }
        char text[256];
        pkt->bufToStr(text, sizeof text);
        pkt->bufToStr(text, sizeof text);
        pkt->bufToUByte4();  // flags
        for (int i = 0; i < 3; i++) {
            pkt->bufToUByte2();  // simulated, real and last update intervals
        }
        x = pkt->bufToByte4();
        y = pkt->bufToByte4();
        pkt->bufToByte4();  // z
        th = pkt->bufToByte4();
        for (int i = 0; i < 4; i++) {
            pkt->bufToByte4();  // latitude, longitude, altitude, DOP
        }
        odomErrorX = pkt->bufToByte4() / 10e6;
        odomErrorY = pkt->bufToByte4() / 10e6;
        odomErrorTh = pkt->bufToByte4() / 10e6;
        count++;
        return true;
    }

    ArRobot *myRobot;
    ArRetFunctor1C<bool, SimStat, ArRobotPacket *> myHandler;
};

}  // namespace mjxbot

#endif
