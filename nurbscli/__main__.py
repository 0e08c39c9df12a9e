from nurbscli.cli.main import main

main()
